/*
 * msvctl -- 6-DOF rigid-body + hydrodynamic model (Fossen/SNAME conventions).
 *
 * eta = [x y z phi theta psi] in NED (z down), nu = [u v w p q r] in body axes.
 * Forces first, moments second. SI units, angles in radians. Letter eq. (1).
 */
#ifndef MSVCTL_MODEL_H
#define MSVCTL_MODEL_H

#include "msvctl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** |cos(theta)| below this makes J and J_dot report MSV_E_GIMBAL. */
#define MSV_GIMBAL_COS_MIN 1e-6

/* ---- the ranges msv_vehicle_check accepts (MSV_E_PARAM outside them) ----
 * From a hand-sized micro-ROV to the largest submarine, with room on both sides: beyond them
 * a number is a units mistake (t for kg, mm for m) or a placeholder (1e-30), and float's
 * products of M, the restoring terms and the lever arms would leave its range. The ranges
 * are per field; M = M_RB + M_A must also pass the SPD test, whose pivot bound (64 eps of
 * M's largest diagonal entry) refuses, in float, an M whose diagonal spreads by more than
 * about 1e5 (a CG 1 km off the origin spreads it by 1e6). */

/* mass, kg: 0.1 kg (below any vehicle that carries thrusters and sensors) .. 1e8 kg (the
 * largest submarines displace 4.8e7 kg submerged). */
#define MSV_VEHICLE_MASS_MIN 0.1
#define MSV_VEHICLE_MASS_MAX 1e8

/* the diagonal of inertia_cg, kg m^2: the mass range times a radius of gyration of 1 cm ..
 * 1 km; also the bound on |every entry| of added_mass (of the order of the displaced mass in
 * translation and of the inertia in rotation: no entry beyond the largest inertia). */
#define MSV_VEHICLE_INERTIA_MIN 1e-5
#define MSV_VEHICLE_INERTIA_MAX 1e14

/* |every coordinate| of r_g, r_b and thruster_pos, m: the points lie on the vehicle, and
 * the longest submarines are under 200 m. */
#define MSV_VEHICLE_LENGTH_MAX 1000.0

/* weight and buoyancy per kg of mass, N/kg: 0 .. 100. W = m g (g = 9.78 .. 9.83 m/s^2) and
 * B = rho g V stay within a few g times the mass for anything that dives; 100 N/kg refuses
 * a weight in N with the mass in t (a factor 1000). */
#define MSV_VEHICLE_FORCE_PER_MASS_MAX 100.0

/**
 * Vehicle parameters. All caller-filled; validated by msv_vehicle_check().
 *
 * The rigid-body mass matrix is built from mass, r_g and the inertia tensor
 * about the centre of gravity (body axes):
 *   M_RB = [[m I, -m S(r_g)], [m S(r_g), I_g - m S(r_g)^2]],
 * and M = M_RB + M_A must be symmetric positive definite.
 */
typedef struct msv_vehicle {
    msv_real mass;                 /* m, kg (MSV_VEHICLE_MASS_MIN .. MSV_VEHICLE_MASS_MAX) */
    msv_real inertia_cg[3][3];     /* I_g about CG, kg m^2 (symmetric; diagonal within
                                    * MSV_VEHICLE_INERTIA_MIN .. MSV_VEHICLE_INERTIA_MAX) */
    msv_real r_g[3];               /* CG relative to body origin CO, m (MSV_VEHICLE_LENGTH_MAX) */
    msv_real r_b[3];               /* CB relative to CO, m (MSV_VEHICLE_LENGTH_MAX) */
    msv_real weight;               /* W = m g, N (0 .. MSV_VEHICLE_FORCE_PER_MASS_MAX m) */
    msv_real buoyancy;             /* B = rho g V, N (0 .. MSV_VEHICLE_FORCE_PER_MASS_MAX m) */
    msv_real added_mass[6][6];     /* M_A (symmetric; |entries| <= MSV_VEHICLE_INERTIA_MAX) */
    msv_real d_lin[6];             /* linear damping diagonal (>= 0) */
    msv_real d_quad[6];            /* quadratic damping diagonal (>= 0): D = diag(d_lin + d_quad |nu|) */
    unsigned n_thrusters;          /* 1 .. MSV_MAX_THRUSTERS */
    msv_real thruster_pos[MSV_MAX_THRUSTERS][3]; /* r_i, m, body axes (MSV_VEHICLE_LENGTH_MAX) */
    msv_real thruster_dir[MSV_MAX_THRUSTERS][3]; /* u_i, normalised by the library */
    int use_limits;                /* nonzero: clip thrust i to [thrust_min[i], thrust_max[i]] */
    msv_real thrust_min[MSV_MAX_THRUSTERS];      /* N (<= 0) */
    msv_real thrust_max[MSV_MAX_THRUSTERS];      /* N (>= 0) */
} msv_vehicle;

/**
 * What the controller keeps of its nominal vehicle besides M (msv_ctrl.hydro, filled by
 * msv_ctrl_init): the damping diagonals and the restoring data,
 *   g(eta) from W - B and r_g W - r_b B (Fossen eq. 4.6).
 */
typedef struct msv_hydro {
    msv_real d_lin[6];      /* linear damping diagonal */
    msv_real d_quad[6];     /* quadratic damping diagonal */
    msv_real w_minus_b;     /* W - B, N */
    msv_real moment[3];     /* r_g W - r_b B, N m */
} msv_hydro;

/** Checks every field of a vehicle (finite, signs, the ranges above, sizes, M SPD,
 *  directions). */
msv_status msv_vehicle_check(const msv_vehicle *veh);

/** J(eta) = blockdiag(R_zyx, T_zyx) (6x6, row-major). MSV_E_GIMBAL near cos(theta) = 0. */
msv_status msv_model_J(const msv_real eta[6], msv_real J[6][6]);

/** J^-1(eta) = blockdiag(R', T^-1); regular for every theta. */
msv_status msv_model_J_inv(const msv_real eta[6], msv_real Jinv[6][6]);

/** dJ/dt along the motion eta_dot = J nu. MSV_E_GIMBAL near cos(theta) = 0. */
msv_status msv_model_J_dot(const msv_real eta[6], const msv_real nu[6], msv_real Jdot[6][6]);

/** M = M_RB + M_A. Does not check SPD (msv_vehicle_check does). */
msv_status msv_model_mass_matrix(const msv_vehicle *veh, msv_real M[6][6]);

/** C(nu) from a symmetric mass matrix M (skew-symmetric form: nu' C nu = 0). */
msv_status msv_model_coriolis(msv_real M[6][6], const msv_real nu[6], msv_real C[6][6]);

/** D(nu) = diag(d_lin + d_quad |nu|). */
msv_status msv_model_damping(const msv_vehicle *veh, const msv_real nu[6], msv_real D[6][6]);

/** Restoring vector g(eta) from W, B, r_g, r_b (Fossen eq. 4.6). */
msv_status msv_model_restoring(const msv_vehicle *veh, const msv_real eta[6], msv_real g[6]);

/** Model residual n(eta, nu) = C(nu) nu + D(nu) nu + g(eta), with M given. */
msv_status msv_model_residual(const msv_vehicle *veh, msv_real M[6][6],
                              const msv_real eta[6], const msv_real nu[6], msv_real n[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_MODEL_H */
