/*
 * One control step of a small 6-thruster vehicle with the installed msvctl library.
 *
 * The vehicle is at rest, level, at the origin; the reference is 1 m ahead. On the
 * first step the observer estimate is 0, J = I and g = 0, so the commanded wrench is
 * a pure surge force (m + X_udot) k0 * 1 m, shared equally by the two surge thrusters
 * (minimum-norm allocation). Prints the status, the wrench and the thrust.
 */
#include <stdio.h>
#include <string.h>

#include "msvctl/msvctl.h"

#define MASS 100.0          /* kg */
#define ADDED_SURGE 10.0    /* X_udot, kg */
#define ARM 0.5             /* thruster lever arm, m */

static void set_thruster(msv_vehicle *v, unsigned i, double x, double y, double z, double ux,
                         double uy, double uz)
{
    v->thruster_pos[i][0] = (msv_real)x;
    v->thruster_pos[i][1] = (msv_real)y;
    v->thruster_pos[i][2] = (msv_real)z;
    v->thruster_dir[i][0] = (msv_real)ux;
    v->thruster_dir[i][1] = (msv_real)uy;
    v->thruster_dir[i][2] = (msv_real)uz;
}

int main(void)
{
    msv_ctrl_config cfg;
    msv_ctrl ctrl;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_vehicle *v = &cfg.vehicle;
    msv_status st;
    unsigned i;

    /* The package exports MSV_USE_FLOAT with the target: msv_real here must be the
       library's own, or every struct below would have the wrong layout. */
    if ((sizeof(msv_real) == sizeof(float)) != (msv_real_is_float() != 0)) {
        fprintf(stderr, "msv_real precision differs from the installed library's\n");
        return 2;
    }
    st = msv_ctrl_config_default(&cfg);
    if (st != MSV_OK) {
        fprintf(stderr, "config_default: %s\n", msv_status_str(st));
        return 1;
    }
    v->mass = (msv_real)MASS;
    for (i = 0; i < 3; ++i) {
        v->inertia_cg[i][i] = (msv_real)10.0;
    }
    v->weight = v->buoyancy = (msv_real)(MASS * 9.81);
    for (i = 0; i < 6; ++i) {
        v->added_mass[i][i] = (msv_real)ADDED_SURGE;
        v->d_lin[i] = (msv_real)20.0;
        v->d_quad[i] = (msv_real)40.0;
    }
    /* surge pair (surge + yaw), one sway, a vertical triangle (heave, roll, pitch) */
    v->n_thrusters = 6;
    set_thruster(v, 0, 0.0, ARM, 0.0, 1.0, 0.0, 0.0);
    set_thruster(v, 1, 0.0, -ARM, 0.0, 1.0, 0.0, 0.0);
    set_thruster(v, 2, ARM, 0.0, 0.0, 0.0, 0.0, 1.0);
    set_thruster(v, 3, -ARM, 0.0, 0.0, 0.0, 0.0, 1.0);
    set_thruster(v, 4, 0.0, ARM, 0.0, 0.0, 0.0, 1.0);
    set_thruster(v, 5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);

    st = msv_ctrl_init(&ctrl, &cfg);
    if (st != MSV_OK) {
        fprintf(stderr, "ctrl_init: %s\n", msv_status_str(st));
        return 1;
    }
    memset(&in, 0, sizeof in);
    in.eta_r[0] = (msv_real)1.0;
    st = msv_ctrl_step(&ctrl, &in, &out);
    printf("msvctl %s (%s)\n", msv_version(), msv_real_is_float() ? "float" : "double");
    printf("status: %s\n", msv_status_str(st));
    if (st != MSV_OK) {
        return 1;
    }
    printf("tau:");
    for (i = 0; i < 6; ++i) {
        printf(" %.6g", (double)out.tau_cmd[i]);
    }
    printf("\nthrust:");
    for (i = 0; i < v->n_thrusters; ++i) {
        printf(" %.6g", (double)out.thrust[i]);
    }
    printf("\n");
    return 0;
}
