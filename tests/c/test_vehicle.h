/*
 * The vehicle of the C unit tests: python/msvctl/vehicles/jiaolong.toml, the file the
 * Python package loads. tests/c/CMakeLists.txt generates test_vehicle_data.h from it at
 * build time (tools/gen_test_vehicle.py): the same thrusters in the same order (T1..T4
 * stern, T5, T6 vertical, T7, T8 lateral), the same inertias, the same limits, every
 * number exact. Limits off (use_limits = 0) unless a test sets them.
 */
#ifndef MSVCTL_TEST_VEHICLE_H
#define MSVCTL_TEST_VEHICLE_H

#include <math.h>
#include <string.h>

#include "check.h"
#include "test_vehicle_data.h"

#if TV_N_THRUSTERS > MSV_MAX_THRUSTERS
#error "the vehicle file has more thrusters than MSV_MAX_THRUSTERS"
#endif

/* Unit direction of thruster i, in double (the file's axis, normalised). */
static inline void tv_dir(unsigned i, double u[3])
{
    const double *d = tv_direction[i];
    const double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    unsigned j;
    for (j = 0; j < 3; ++j) {
        u[j] = d[j] / n;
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
    v->buoyancy = R(TV_BUOYANCY_RATIO * TV_MASS * TV_G);
    for (i = 0; i < 6; ++i) {
        v->added_mass[i][i] = R(tv_added[i]);
        v->d_lin[i] = R(tv_dlin[i]);
        v->d_quad[i] = R(tv_dquad[i]);
    }
    v->n_thrusters = TV_N_THRUSTERS;
    for (i = 0; i < TV_N_THRUSTERS; ++i) {
        double u[3];
        tv_dir(i, u);
        for (j = 0; j < 3; ++j) {
            v->thruster_pos[i][j] = R(tv_pos[i][j]);
            v->thruster_dir[i][j] = R(u[j]);
        }
        v->thrust_min[i] = R(tv_thrust_min[i]);
        v->thrust_max[i] = R(tv_thrust_max[i]);
    }
    v->use_limits = 0;
}

/* Hand-built M = M_RB + M_A of the test vehicle (r_g = (0, 0, zg), diagonal I_g, M_A: the
 * generator refuses a vehicle file without this structure). */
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
