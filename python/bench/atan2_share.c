/* The share of libm's atan2 in a CasADi n = 2 flat map (BENCHMARKS.md, "the robot folded in"):
 * times the map of one CasADi library (any formulation without a p input, e.g. folded_leibniz)
 * and, in the same loop shape, two atan2 calls on unit vectors (the flat map's q has two angles
 * at n = 2, each atan2 of a unit vector e_i), the fastest of 200 rounds of each. Not part of CI:
 *
 *     cc -O3 -o target/atan2_share python/bench/atan2_share.c -ldl -lm
 *     target/atan2_share target/casadi/libcasadi_folded_leibniz_flat_map_n2.so
 *
 * The jets are random (orders 0..6 in +-0.05, the accelerations in +-1, as `xynr bench`'s are),
 * not the bench's: the map's time hardly depends on them, and the ratio that matters comes from
 * `xynr bench` itself. */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef long long casadi_int;
typedef int (*eval_fn)(const double **, double **, casadi_int *, double *, int);

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

static double uniform(double a, double b) { return a + (b - a) * (rand() / (double)RAND_MAX); }

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s LIBRARY.so (a CasADi flat_map_n2 without a p input)\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW);
    eval_fn f = lib ? (eval_fn)dlsym(lib, "flat_map_n2") : NULL;
    casadi_int (*n_in)(void) = lib ? (casadi_int(*)(void))dlsym(lib, "flat_map_n2_n_in") : NULL;
    if (!f || !n_in || n_in() != 3) {
        fprintf(stderr, "%s: not a CasADi flat_map_n2 with inputs sigma, cx, cy\n", argv[1]);
        return 1;
    }
    enum { JETS = 32, ROUNDS = 200, REPS = 30 };
    double cx[JETS][7], cy[JETS][7], ux[2 * JETS], uy[2 * JETS];
    srand(1);
    for (int k = 0; k < JETS; k++) {
        for (int i = 0; i < 7; i++) {
            cx[k][i] = uniform(-0.05, 0.05);
            cy[k][i] = uniform(-0.05, 0.05);
        }
        cx[k][2] = uniform(-1, 1);
        cy[k][2] = uniform(-1, 1);
    }
    for (int k = 0; k < 2 * JETS; k++) {
        double a = uniform(-3.14159, 3.14159);
        ux[k] = cos(a);
        uy[k] = sin(a);
    }
    double sigma[2] = {1, 1}, q[4], qd[4], acc[2], thdd[2], lrap[2], w[4096];
    casadi_int iw[64];
    volatile double sink = 0;
    double best[2] = {INFINITY, INFINITY};
    for (int r = 0; r < ROUNDS; r++) {
        for (int which = 0; which < 2; which++) {
            double t = now_ns();
            for (int k = 0; k < REPS; k++) {
                for (int j = 0; j < JETS; j++) {
                    if (which == 0) {
                        const double *arg[3] = {sigma, cx[j], cy[j]};
                        double *res[5] = {q, qd, acc, thdd, lrap};
                        if (f(arg, res, iw, w, 0) != 0) {
                            fprintf(stderr, "the CasADi map failed on jet %d\n", j);
                            return 1;
                        }
                        sink += q[2];
                    } else {
                        sink += atan2(uy[2 * j], ux[2 * j]) + atan2(uy[2 * j + 1], ux[2 * j + 1]);
                    }
                }
            }
            double d = (now_ns() - t) / (REPS * JETS);
            if (d < best[which]) best[which] = d;
        }
    }
    printf("CasADi flat_map_n2: %.1f ns per call; two atan2: %.1f ns per call (%.0f%%)\n", best[0], best[1],
           100 * best[1] / best[0]);
    return 0;
}
