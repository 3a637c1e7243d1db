/*
 * The 8-thruster JIAOLONG estimate of DESIGN.md section 3, built in C for the unit
 * tests (the Python package reads the same numbers from vehicles/jiaolong.toml).
 * Stern thrusters: at (-3.9, +-0.9, +-0.6) m, 20 deg out of the x axis, the tilt
 * split equally between -y sign(y) and -z sign(z); verticals at (0.8, +-1.4, 0)
 * along +z; laterals at (3.0, 0, 0.3) and (-2.6, 0, 0.3) along +y. Limits off.
 */
#ifndef MSVCTL_TEST_VEHICLE_H
#define MSVCTL_TEST_VEHICLE_H

#include <math.h>
#include <string.h>

#include "check.h"

#define TV_MASS 22000.0
#define TV_G 9.81
#define TV_ZG 0.15
#define TV_TILT_DEG 20.0
#define TV_THRUST_LIMIT 900.0

static const double tv_inertia[3] = {2.26e4, 8.67e4, 8.39e4};
static const double tv_added[6] = {2.2e3, 1.76e4, 2.2e4, 4.5e3, 4.3e4, 3.5e4};
static const double tv_dlin[6] = {1.2e3, 3.0e3, 3.5e3, 8.0e3, 2.0e4, 1.5e4};
static const double tv_dquad[6] = {1.5e3, 6.0e3, 1.0e4, 1.0e4, 6.0e4, 5.0e4};
static const double tv_pos[8][3] = {
    {-3.9, 0.9, 0.6}, {-3.9, -0.9, 0.6}, {-3.9, 0.9, -0.6}, {-3.9, -0.9, -0.6},
    {0.8, 1.4, 0.0},  {0.8, -1.4, 0.0},  {3.0, 0.0, 0.3},   {-2.6, 0.0, 0.3},
};

/* Unit direction of thruster i, in double (the hand-computed reference). */
static inline void tv_dir(unsigned i, double u[3])
{
    if (i < 4) {
        const double t = TV_TILT_DEG * TEST_PI / 180.0;
        const double sy = tv_pos[i][1] > 0.0 ? 1.0 : -1.0;
        const double sz = tv_pos[i][2] > 0.0 ? 1.0 : -1.0;
        u[0] = cos(t);
        u[1] = -sy * sin(t) / sqrt(2.0);
        u[2] = -sz * sin(t) / sqrt(2.0);
    } else if (i < 6) {
        u[0] = 0.0;
        u[1] = 0.0;
        u[2] = 1.0;
    } else {
        u[0] = 0.0;
        u[1] = 1.0;
        u[2] = 0.0;
    }
}

/* msv_alloc_init with thrust weights only (NULL: the defaults), as most tests need */
static inline msv_status alloc_init_w(msv_alloc *a, const msv_vehicle *v, const msv_real *w)
{
    msv_alloc_config cfg;
    unsigned i;
    if (w == NULL) {
        return msv_alloc_init(a, v, NULL);
    }
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        cfg.weight[i] = w[i];
    }
    return msv_alloc_init(a, v, &cfg);
}

static inline void test_vehicle(msv_vehicle *v)
{
    unsigned i, j;
    memset(v, 0, sizeof *v);
    v->mass = R(TV_MASS);
    for (i = 0; i < 3; ++i) {
        v->inertia_cg[i][i] = R(tv_inertia[i]);
    }
    v->r_g[2] = R(TV_ZG);
    v->weight = R(TV_MASS * TV_G);
    v->buoyancy = R(TV_MASS * TV_G);
    for (i = 0; i < 6; ++i) {
        v->added_mass[i][i] = R(tv_added[i]);
        v->d_lin[i] = R(tv_dlin[i]);
        v->d_quad[i] = R(tv_dquad[i]);
    }
    v->n_thrusters = 8;
    for (i = 0; i < 8; ++i) {
        double u[3];
        tv_dir(i, u);
        for (j = 0; j < 3; ++j) {
            v->thruster_pos[i][j] = R(tv_pos[i][j]);
            v->thruster_dir[i][j] = R(u[j]);
        }
        v->thrust_min[i] = R(-TV_THRUST_LIMIT);
        v->thrust_max[i] = R(TV_THRUST_LIMIT);
    }
    v->use_limits = 0;
}

/* Hand-built M = M_RB + M_A of the test vehicle (r_g = (0, 0, zg), diagonal I_g, M_A). */
static inline void tv_mass_matrix(double M[6][6])
{
    const double m = TV_MASS, zg = TV_ZG;
    unsigned i, j;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            M[i][j] = 0.0;
        }
        M[i][i] = tv_added[i] + (i < 3 ? m : tv_inertia[i - 3]);
    }
    /* -m S(r_g) with S(r_g) = [[0, -zg, 0], [zg, 0, 0], [0, 0, 0]] */
    M[0][4] = m * zg;
    M[1][3] = -m * zg;
    M[4][0] = m * zg;
    M[3][1] = -m * zg;
    /* I_g - m S(r_g)^2: S^2 = diag(-zg^2, -zg^2, 0) */
    M[3][3] += m * zg * zg;
    M[4][4] += m * zg * zg;
}

/*
 * Six thrusters in pairs at +-a on the axes: 0, 1 along x at y = +-a; 2, 3 along y at
 * z = +-a; 4, 5 along z at x = +-a. Columns of B: [1 0 0 0 0 -a], [1 0 0 0 0 a],
 * [0 1 0 -a 0 0], [0 1 0 a 0 0], [0 0 1 0 -a 0], [0 0 1 0 a 0]. With unit weights the
 * minimum-norm allocation of (X, Y, Z, K, M, N) is T0,1 = X/2 -+ N/(2a), T2,3 = Y/2 -+ K/(2a),
 * T4,5 = Z/2 -+ M/(2a). Mass properties from the test vehicle.
 */
static inline void cross_vehicle(msv_vehicle *v, double a, double limit)
{
    static const double pos[6][3] = {{0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                     {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}};
    unsigned i, j;
    test_vehicle(v);
    v->n_thrusters = 6u;
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        for (j = 0; j < 3; ++j) {
            v->thruster_pos[i][j] = R(i < 6u ? a * pos[i][j] : 0.0);
            v->thruster_dir[i][j] = R(i < 6u && j == i / 2u ? 1.0 : 0.0);
        }
        v->thrust_min[i] = R(-limit);
        v->thrust_max[i] = R(limit);
    }
}

#endif /* MSVCTL_TEST_VEHICLE_H */
