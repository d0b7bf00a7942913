/* Time per xynr_n@N@_tracker_step on the host (tests/firmware/tracker-size.sh substitutes @N@): a robot
 * at rest, all links up, on a plan that holds CP_n still, with the force output on; prints
 * microseconds per step. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <stdio.h>
#include <time.h>
#include "xynr_n@N@_tracker.h"

#define NN @N@
#define DEG (4 * NN + 3)
#define ORD (2 * NN + 3)
#define K (2 * NN + 2)
#define STEPS 200000

static double rows[2][ORD * (DEG + 1)];

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(void)
{
    xynr_n@N@_params p;
    xynr_n@N@_tracker tr, saved;
    xynr_n@N@_tracker_out out;
    xynr_n@N@_masses ms;
    xynr_plan plan;
    double gains[K], zeta0[2 * NN], sigma[NN], q[NN + 2], qd[NN + 2], binom = 1.0, sink = 0.0, t0, t_step, t_copy, cp_y = 1.0;
    int i, j, status = 0;
    for (i = 0; i < NN; i++) {
        p.l[i] = 2.0 / 3.0;
        for (j = 0; j < NN; j++) p.lambda[i][j] = i < j ? 0.3 : 0.0;
        cp_y += p.l[i];
    }
    p.g0 = 9.81;
    for (i = 0; i < NN + 2; i++) q[i] = qd[i] = 0.0;
    q[0] = 1.0;
    q[1] = 1.0;
    for (i = 0; i < NN; i++) q[2 + i] = 1.5707963267948966;
    /* (s + 2)^K: gains w_j = C(K, j) 2^(K - j) */
    for (j = 0; j < K; j++) {
        double pw = 1.0;
        for (i = 0; i < K - j; i++) pw *= 2.0;
        gains[j] = binom * pw;
        binom = binom * (K - j) / (j + 1);
    }
    for (i = 0; i < 2 * NN; i++) zeta0[i] = i == 0 ? 9.81 : 0.0;
    for (i = 0; i < NN; i++) sigma[i] = 1.0;
    plan.duration = 10.0;
    plan.origin[0] = 1.0;
    plan.origin[1] = cp_y;
    plan.degree = DEG;
    plan.orders = ORD;
    plan.rows[0] = rows[0];
    plan.rows[1] = rows[1];
    if (xynr_n@N@_tracker_init(&tr, &p, &plan, sigma, gains, 0.001, zeta0) != 0) return 1;
    /* uniform rods of 1 kg: the force output is part of every timed step */
    for (i = 0; i < NN; i++) {
        ms.m[i] = 1.0;
        ms.d[i] = 0.5;
        ms.inertia[i] = 1.0 / 12.0;
        ms.spacing[i] = p.l[i];
    }
    for (i = 0; i < 4; i++) ms.base_mass[i / 2][i % 2] = 0.0;
    if (xynr_n@N@_tracker_set_masses(&tr, &ms) != 0) return 1;
    status |= xynr_n@N@_tracker_step(&tr, 0.0, q, qd, &out);
    saved = tr;
    t0 = seconds();
    for (i = 0; i < STEPS; i++) {
        tr = saved;
        status |= xynr_n@N@_tracker_step(&tr, 1e-3 * (i % 10000), q, qd, &out);
        sink += out.a[0];
    }
    t_step = seconds() - t0;
    t0 = seconds();
    for (i = 0; i < STEPS; i++) {
        tr = saved;
        sink += tr.zeta[i % (2 * NN)];
    }
    t_copy = seconds() - t0;
    if (status != 0) {
        fprintf(stderr, "a step failed: %s\n", xynr_n@N@_tracker_status_name(status));
        return 1;
    }
    printf("%.2f\n", 1e6 * (t_step - t_copy) / STEPS + 0.0 * sink);
    return 0;
}
