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
    {
        /* allocation alone, limits on: wrenches drawn uniformly in +-4 x the largest thrust
         * limit per axis (N, N m), most of which saturate, against the unsaturated case */
        msv_alloc al;
        msv_alloc_out ao;
        msv_vehicle v = cfg.vehicle;
        msv_real taus[64][6];
        unsigned seed = 12345u, it_max = 0u, it_sum = 0u, n_sat = 0u, j;
        double tmax = 0.0;
        v.use_limits = 1;
        for (k = 0; k < (int)v.n_thrusters; ++k) {
            tmax = (double)v.thrust_max[k] > tmax ? (double)v.thrust_max[k] : tmax;
        }
        if (msv_alloc_init(&al, &v, NULL) != MSV_OK) {
            return 1;
        }
        for (k = 0; k < 64; ++k) {
            for (j = 0; j < 6; ++j) {
                seed = seed * 1103515245u + 12345u;
                taus[k][j] = (msv_real)(4.0 * tmax * ((double)(seed >> 8) / 8388608.0 - 1.0));
            }
            if (msv_alloc_run(&al, taus[k], &ao) != MSV_OK) {
                return 1;
            }
            it_max = ao.iterations > it_max ? ao.iterations : it_max;
            it_sum += ao.iterations;
            n_sat += ao.iterations > 0u ? 1u : 0u;
        }
        for (r = 0; r < REPEATS; ++r) {
            double t0 = now_ns();
            for (k = 0; k < CALLS; ++k) {
                if (msv_alloc_run(&al, taus[k % 64], &ao) != MSV_OK) {
                    return 1;
                }
            }
            ns[r] = (now_ns() - t0) / CALLS;
        }
        report("alloc, +-4 Tmax mix", ns);
        printf("  of 64 wrenches %u saturate; active-set iterations mean %.1f, max %u\n", n_sat,
               n_sat ? (double)it_sum / n_sat : 0.0, it_max);
        for (r = 0; r < REPEATS; ++r) {
            double t0 = now_ns();
            for (k = 0; k < CALLS; ++k) {
                msv_real small[6];
                for (j = 0; j < 6; ++j) {
                    small[j] = taus[k % 64][j] * (msv_real)0.02;
                }
                if (msv_alloc_run(&al, small, &ao) != MSV_OK) {
                    return 1;
                }
            }
            ns[r] = (now_ns() - t0) / CALLS;
        }
        report("alloc, unsaturated", ns);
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
