/* A 1 kHz robot loop in C against the slipguard sidecar, through libslipguard_robot: the
 * shape of a libfranka control callback. It plays a plan (joints 1 and 4 of the Panda
 * swinging around the ready pose, or a joint CSV given as argv[3]: t,q1..qN,dq1..dqN,
 * ddq1..ddqN at 1 ms), commands the library's setpoint every tick on absolute deadlines,
 * checks every step against the robot's limits itself, and prints a JSON summary.
 *
 * Another robot than the Panda: argv[4] names it as slipguard_robot_open_on does ("fr3",
 * or a grasp file, e.g. a UR5e's), argv[5] gives its joints (N = 6 or 7, the CSV's columns
 * per block), argv[6..8] the velocity, acceleration and jerk limits the loop checks its
 * steps against (every joint). A 6-joint plan is passed in the payloads' 7 slots per row,
 * the seventh 0 (SLIPGUARD_DOF); the setpoints come back so.
 *
 *   cc -std=c11 -O2 -Wall -Werror -I rt/include rt/examples/c/robot_loop.c \
 *      -L target/release -lslipguard_robot -Wl,-rpath,target/release -lm -o robot_loop
 *   ./robot_loop PREFIX SECONDS [plan.csv [ROBOT N VMAX AMAX JMAX]] */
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

/* Reads t,q1..qN,dq1..dqN,ddq1..ddqN rows into SLIPGUARD_DOF slots per row (the slots
 * past N are 0). */
static size_t read_csv(const char *path, int joints, double **q, double **dq, double **ddq) {
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t cap = 4096, n = 0;
    *q = calloc(cap * 7, sizeof **q);
    *dq = calloc(cap * 7, sizeof **dq);
    *ddq = calloc(cap * 7, sizeof **ddq);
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
        for (int j = 0; j < 7; j++) (*q)[n * 7 + j] = j < joints ? strtod(p + 1, &p) : 0.0;
        for (int j = 0; j < 7; j++) (*dq)[n * 7 + j] = j < joints ? strtod(p + 1, &p) : 0.0;
        for (int j = 0; j < 7; j++) (*ddq)[n * 7 + j] = j < joints ? strtod(p + 1, &p) : 0.0;
        n++;
    }
    fclose(f);
    return n;
}

int main(int argc, char **argv) {
    if (argc < 3 || (argc > 4 && argc != 9)) {
        fprintf(stderr, "usage: %s PREFIX SECONDS [plan.csv [ROBOT N VMAX AMAX JMAX]]\n",
                argv[0]);
        return 2;
    }
    const char *prefix = argv[1];
    double secs = atof(argv[2]);
    const uint64_t dt = 1000000; /* 1 ms */
    const char *robot = NULL;
    int joints = 7;
    double v_max[SLIPGUARD_DOF], a_max[SLIPGUARD_DOF], j_max[SLIPGUARD_DOF];
    memcpy(v_max, V_MAX, sizeof v_max);
    memcpy(a_max, A_MAX, sizeof a_max);
    memcpy(j_max, J_MAX, sizeof j_max);
    if (argc == 9) {
        robot = argv[4];
        joints = atoi(argv[5]);
        if (joints < 6 || joints > SLIPGUARD_DOF) {
            fprintf(stderr, "N: expected 6 or 7 joints, found %s\n", argv[5]);
            return 2;
        }
        for (int j = 0; j < SLIPGUARD_DOF; j++) {
            v_max[j] = atof(argv[6]);
            a_max[j] = atof(argv[7]);
            j_max[j] = atof(argv[8]);
        }
    }
    double *q, *dq, *ddq;
    size_t n;
    if (argc > 3) {
        n = read_csv(argv[3], joints, &q, &dq, &ddq);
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
    slipguard_robot *r = robot ? slipguard_robot_open_on(robot, prefix, "slipguard-c-robot", q,
                                                         dq, ddq, n, dt, NULL, err, sizeof err)
                               : slipguard_robot_open(prefix, "slipguard-c-robot", q, dq, ddq,
                                                      n, dt, NULL, err, sizeof err);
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
    uint64_t late = 0, ticks = 0, unused_nonzero = 0;
    for (t = t0; !slipguard_robot_done(r, t); t += dt) {
        slipguard_sleep_until(t);
        if (slipguard_now_ns() > t + dt / 2) late++;
        if (slipguard_robot_tick(r, t, &sp) != SLIPGUARD_ROBOT_OK) return 4;
        ticks++;
        /* The unused slots of a 6-joint robot stay 0. */
        for (int j = joints; j < SLIPGUARD_DOF; j++)
            if (sp.q[j] != 0.0 || sp.dq[j] != 0.0 || sp.ddq[j] != 0.0) unused_nonzero++;
        /* What a Franka checks: no step beyond the limits in one tick. */
        if (have_prev)
            for (int j = 0; j < joints; j++) {
                double s[3] = {fabs(sp.q[j] - prev.q[j]) / (v_max[j] * 1e-3),
                               fabs(sp.dq[j] - prev.dq[j]) / (a_max[j] * 1e-3),
                               fabs(sp.ddq[j] - prev.ddq[j]) / (j_max[j] * 1e-3)};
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
           "\"rejected_inputs\": %llu, \"guard_corrections\": %llu, \"unused_slot_nonzero\": %llu}\n",
           (unsigned long long)ticks, (unsigned long long)late,
           (unsigned long long)st.from_guard, (unsigned long long)st.from_plan,
           (unsigned long long)st.blended, (unsigned long long)st.corrected_taken,
           (unsigned long long)st.corrected_refused, worst[0], worst[1], worst[2],
           has_status ? status.version : 0u, has_status ? (int)status.state : -1,
           has_status ? (unsigned long long)status.rejected_inputs : 0ull,
           has_status ? (unsigned long long)status.corrections : 0ull,
           (unsigned long long)unused_nonzero);
    slipguard_robot_close(r);
    free(q);
    free(dq);
    free(ddq);
    return 0;
}
