/*
 * Times msv_ctrl_step and msv_plant_step. The controller configuration comes from a file
 * holding a msv_ctrl_config written by bench.py from the scenario (so no vehicle numbers
 * live here). Prints one line per case: name, median ns per call over repeats, min, max.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "msvctl/msvctl.h"

#define REPEATS 15
#define CALLS 2000

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void report(const char *name, double *ns)
{
    qsort(ns, REPEATS, sizeof(double), cmp);
    printf("%-22s median %8.1f ns  min %8.1f  max %8.1f\n", name, ns[REPEATS / 2], ns[0],
           ns[REPEATS - 1]);
}

int main(int argc, char **argv)
{
    static const char *names[3] = {"dob-mpc step", "i-mpc step", "dob-smc step"};
    msv_ctrl_config cfg;
    msv_ctrl ctrl;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_plant plant;
    double ns[REPEATS];
    msv_real d[6 * 21];
    FILE *f;
    int kind, r, k;
    if (argc != 2) {
        fprintf(stderr, "usage: bench_ctrl CONFIG.bin (written by bench/bench.py)\n");
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (f == NULL || fread(&cfg, sizeof(cfg), 1, f) != 1) {
        fprintf(stderr, "bench_ctrl: cannot read a msv_ctrl_config from %s\n", argv[1]);
        return 2;
    }
    fclose(f);
    printf("msvctl %s, msv_real = %s, sizeof(msv_ctrl) = %u bytes\n", msv_version(),
           msv_real_is_float() ? "float" : "double", (unsigned)sizeof(msv_ctrl));
    for (kind = 0; kind < 3; ++kind) {
        cfg.kind = (msv_ctrl_kind)kind;
        if (msv_ctrl_init(&ctrl, &cfg) != MSV_OK) {
            fprintf(stderr, "bench_ctrl: init failed\n");
            return 1;
        }
        memset(&in, 0, sizeof(in));
        for (r = 0; r < REPEATS; ++r) {
            double t0 = now_ns();
            for (k = 0; k < CALLS; ++k) {
                /* a moving state so that no branch is constant */
                in.eta[0] = (msv_real)(0.001 * k);
                in.nu[0] = (msv_real)(0.5 + 1e-4 * k);
                in.eta[5] = (msv_real)(1e-3 * k);
                if (msv_ctrl_step(&ctrl, &in, &out) != MSV_OK) {
                    return 1;
                }
            }
            ns[r] = (now_ns() - t0) / CALLS;
        }
        report(names[kind], ns);
    }
    if (msv_plant_init(&plant, &cfg.vehicle, &cfg.vehicle) != MSV_OK) {
        return 1;
    }
    memset(d, 0, sizeof(d));
    for (r = 0; r < REPEATS; ++r) {
        double t0 = now_ns();
        for (k = 0; k < CALLS / 10; ++k) {
            msv_real eta[6] = {0}, nu[6] = {0.5, 0, 0, 0, 0, 0}, w[6];
            if (msv_plant_step(&plant, eta, nu, out.thrust, d, 10u, (msv_real)0.005, w, NULL) !=
                MSV_OK) {
                return 1;
            }
        }
        ns[r] = (now_ns() - t0) / (CALLS / 10);
    }
    report("plant step (10 x RK4)", ns);
    return 0;
}
