/* A 1 kHz robot loop in C against the slipguard sidecar, through libslipguard_robot: the
 * shape of a libfranka control callback. It plays a plan (joints 1 and 4 of the Panda
 * swinging around the ready pose, or a joint CSV given as argv[3]: t,q1..q7,dq1..dq7,
 * ddq1..ddq7 at 1 ms), commands the library's setpoint every tick on absolute deadlines,
 * checks every step against the Panda's limits itself, and prints a JSON summary.
 *
 *   cc -std=c11 -O2 -Wall -Werror -I rt/include rt/examples/c/robot_loop.c \
 *      -L target/release -lslipguard_robot -Wl,-rpath,target/release -lm -o robot_loop
 *   ./robot_loop PREFIX SECONDS [plan.csv] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slipguard.h"

static const double Q_READY[SLIPGUARD_DOF] = {0.0, -0.7853981633974483, 0.0, -2.356194490192345,
                                              0.0, 1.5707963267948966, 0.7853981633974483};
/* The Panda's limits (franka documentation), as the guard's. */
static const double V_MAX[SLIPGUARD_DOF] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
static const double A_MAX[SLIPGUARD_DOF] = {15, 7.5, 10, 12.5, 15, 20, 20};
static const double J_MAX[SLIPGUARD_DOF] = {7500, 3750, 5000, 6250, 7500, 10000, 10000};

static size_t read_csv(const char *path, double **q, double **dq, double **ddq) {
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t cap = 4096, n = 0;
    *q = malloc(cap * 7 * sizeof **q);
    *dq = malloc(cap * 7 * sizeof **dq);
    *ddq = malloc(cap * 7 * sizeof **ddq);
    char line[4096];
    while (fgets(line, sizeof line, f)) {
        if (line[0] == 't' || line[0] == '#' || line[0] == '\n') continue;
        if (n == cap) {
            cap *= 2;
            *q = realloc(*q, cap * 7 * sizeof **q);
            *dq = realloc(*dq, cap * 7 * sizeof **dq);
            *ddq = realloc(*ddq, cap * 7 * sizeof **ddq);
        }
        char *p = line;
        strtod(p, &p); /* t */
        for (int j = 0; j < 7; j++) (*q)[n * 7 + j] = strtod(p + 1, &p);
        for (int j = 0; j < 7; j++) (*dq)[n * 7 + j] = strtod(p + 1, &p);
        for (int j = 0; j < 7; j++) (*ddq)[n * 7 + j] = strtod(p + 1, &p);
        n++;
    }
    fclose(f);
    return n;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s PREFIX SECONDS [plan.csv]\n", argv[0]);
        return 2;
    }
    const char *prefix = argv[1];
    double secs = atof(argv[2]);
    const uint64_t dt = 1000000; /* 1 ms */
    double *q, *dq, *ddq;
    size_t n;
    if (argc > 3) {
        n = read_csv(argv[3], &q, &dq, &ddq);
        if (n < 2) {
            fprintf(stderr, "%s: no joint trajectory read\n", argv[3]);
            return 2;
        }
    } else {
        n = (size_t)(secs * 1000.0);
        q = malloc(n * 7 * sizeof *q);
        dq = malloc(n * 7 * sizeof *dq);
        ddq = malloc(n * 7 * sizeof *ddq);
        const double w = 2.0 * 3.14159265358979323846 * 0.25;
        for (size_t i = 0; i < n; i++) {
            double t = (double)i * 1e-3;
            for (int j = 0; j < 7; j++) {
                double a = (j == 0 || j == 3) ? 0.3 : 0.0;
                q[i * 7 + j] = Q_READY[j] + a * sin(w * t);
                dq[i * 7 + j] = a * w * cos(w * t);
                ddq[i * 7 + j] = -a * w * w * sin(w * t);
            }
        }
    }
    char err[512] = {0};
    slipguard_robot *r = slipguard_robot_open(prefix, "slipguard-c-robot", q, dq, ddq, n, dt,
                                              NULL, err, sizeof err);
    if (!r) {
        fprintf(stderr, "slipguard_robot_open: %s\n", err);
        return 3;
    }
    /* Wait up to 5 s for the guard, then start the plan 300 ms later. */
    uint64_t t = slipguard_now_ns();
    for (int i = 0; i < 5000 && !slipguard_robot_guard_seen(r); i++)
        slipguard_sleep_until(t += dt);
    uint64_t t0 = slipguard_now_ns() + dt;
    slipguard_robot_set_plan_start(r, t0 + 300 * dt);
    slipguard_setpoint sp, prev;
    int have_prev = 0;
    double worst[3] = {0, 0, 0};
    uint64_t late = 0, ticks = 0;
    for (t = t0; !slipguard_robot_done(r, t); t += dt) {
        slipguard_sleep_until(t);
        if (slipguard_now_ns() > t + dt / 2) late++;
        if (slipguard_robot_tick(r, t, &sp) != SLIPGUARD_ROBOT_OK) return 4;
        ticks++;
        /* What a Franka checks: no step beyond the limits in one tick. */
        if (have_prev)
            for (int j = 0; j < 7; j++) {
                double s[3] = {fabs(sp.q[j] - prev.q[j]) / (V_MAX[j] * 1e-3),
                               fabs(sp.dq[j] - prev.dq[j]) / (A_MAX[j] * 1e-3),
                               fabs(sp.ddq[j] - prev.ddq[j]) / (J_MAX[j] * 1e-3)};
                for (int k = 0; k < 3; k++)
                    if (s[k] > worst[k]) worst[k] = s[k];
            }
        prev = sp;
        have_prev = 1;
    }
    slipguard_robot_stats st;
    slipguard_status status;
    slipguard_robot_get_stats(r, &st);
    int has_status = slipguard_robot_last_status(r, &status);
    printf("{\"ticks\": %llu, \"late_ticks\": %llu, \"from_guard\": %llu, \"from_plan\": %llu, "
           "\"blended\": %llu, \"corrected_taken\": %llu, \"corrected_refused\": %llu, "
           "\"worst_step\": [%.6f, %.6f, %.6f], \"status_version\": %u, \"status_state\": %d, "
           "\"rejected_inputs\": %llu}\n",
           (unsigned long long)ticks, (unsigned long long)late,
           (unsigned long long)st.from_guard, (unsigned long long)st.from_plan,
           (unsigned long long)st.blended, (unsigned long long)st.corrected_taken,
           (unsigned long long)st.corrected_refused, worst[0], worst[1], worst[2],
           has_status ? status.version : 0u, has_status ? (int)status.state : -1,
           has_status ? (unsigned long long)status.rejected_inputs : 0ull);
    slipguard_robot_close(r);
    free(q);
    free(dq);
    free(ddq);
    return 0;
}
