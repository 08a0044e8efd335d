/* slipguard shared-memory payloads, layout version 5 (docs/protocol.md),
 * and the robot-side library libslipguard_robot (rt/capi) at the end of this file.
 * #[repr(C)] in Rust (rt/src/messages.rs); native-endian; times in CLOCK_MONOTONIC ns;
 * joints in rad, rad/s, rad/s². Checked against the Rust layout by rt/tests/layout.rs. */
#ifndef SLIPGUARD_H_INCLUDED
#define SLIPGUARD_H_INCLUDED

#include <stddef.h>
#include <stdint.h>

#define SLIPGUARD_VERSION 5u
/* Joint slots of every payload: the Panda's and the FR3's 7 joints. A 6-joint arm uses
 * slots 0-5 and leaves slot 6 at exactly 0 in every q, dq and ddq; the guard refuses a
 * message with anything else there (BAD_INPUT) and writes 0 there in Corrected. */
#define SLIPGUARD_DOF 7
#define SLIPGUARD_H 1024
/* Contacts a slipguard_grasp message can carry. */
#define SLIPGUARD_MAX_CONTACTS 16

enum slipguard_state {
    SLIPGUARD_OK = 0,
    SLIPGUARD_CORRECTED = 1,
    SLIPGUARD_UNRESOLVED = 2,
    SLIPGUARD_STALE_INPUT = 3,
    SLIPGUARD_BAD_INPUT = 4
};

enum slipguard_flags {
    SLIPGUARD_FLAG_MODIFIED = 1,
    SLIPGUARD_FLAG_UNSAFE = 2,
    SLIPGUARD_FLAG_UNCHECKED = 4, /* not set by the sidecar any more */
    SLIPGUARD_FLAG_HELD = 8       /* from the horizon held over a bad or stale input */
};

/* "slipguard::JointState", robot -> guard, every cycle (192 bytes). */
typedef struct slipguard_joint_state {
    uint32_t version;
    uint32_t _pad;
    uint64_t seq;
    uint64_t t_ns;
    double q[SLIPGUARD_DOF];
    double dq[SLIPGUARD_DOF];
    double ddq[SLIPGUARD_DOF];
} slipguard_joint_state;

/* "slipguard::Lookahead": sample i is at t0_ns + i*dt_ns, i < len <= SLIPGUARD_H. */
typedef struct slipguard_lookahead {
    uint32_t version;
    uint32_t len;
    uint64_t seq;
    uint64_t t0_ns;
    uint64_t dt_ns;
    /* Optional (version 3): the plan's revision, 0 = not given (the guard then compares
     * every sample it holds). The same while the plan only slides on, one more each time
     * samples already published change, never reused by a restarted planner. */
    uint64_t revision;
    /* With a revision one more than the previous message's: the index in this message of
     * the first sample that differs from the previous revision's at the same time (those
     * before it are the same bit for bit; >= len: none). Ignored otherwise. */
    uint32_t changed_from;
    uint32_t _pad;
    double q[SLIPGUARD_H][SLIPGUARD_DOF];
    double dq[SLIPGUARD_H][SLIPGUARD_DOF];
    double ddq[SLIPGUARD_H][SLIPGUARD_DOF];
} slipguard_lookahead;

/* "slipguard::Corrected", guard -> robot. */
typedef struct slipguard_corrected {
    uint32_t version;
    uint32_t len;
    uint64_t seq;
    uint64_t source_seq;
    uint64_t t0_ns;
    uint64_t dt_ns;
    uint32_t state;
    uint32_t _pad;
    int64_t lag_ns; /* robot behind the plan clock at t0_ns (slow-down), >= 0; version 2 */
    double q[SLIPGUARD_H][SLIPGUARD_DOF];
    double dq[SLIPGUARD_H][SLIPGUARD_DOF];
    double ddq[SLIPGUARD_H][SLIPGUARD_DOF];
    uint8_t flags[SLIPGUARD_H];
} slipguard_corrected;

/* "slipguard::Status", guard -> anyone, every cycle (152 bytes). */
typedef struct slipguard_status {
    uint32_t version;
    uint32_t state;
    uint64_t seq;
    uint64_t cycle;
    uint64_t t_ns;
    uint64_t last_cycle_ns;
    uint64_t max_cycle_ns;
    uint64_t overruns;
    double min_margin;
    int64_t first_violation_ns; /* -1 when there is none */
    uint64_t corrections;
    uint64_t rejected_inputs;
    int64_t lag_ns; /* robot behind the plan clock now (slow-down), >= 0; version 2 */
    /* Contract breaches so far (version 4; docs/protocol.md "Contract checks"): */
    uint64_t skipped_ticks;        /* robot ticks without a joint state */
    uint64_t off_clock_lookaheads; /* lookaheads not covering the robot's next tick */
    uint64_t off_stream_ticks;     /* ticks the robot executed other than the guard's sample */
    /* The grasp (version 5; docs/protocol.md "Grasp changes"): */
    uint64_t grasp_revision; /* revision of the grasp in force, 0 = the sidecar's grasp file */
    uint64_t grasp_build_ns; /* how long building it took off the cycle, 0 for the file */
    uint64_t grasp_refused;  /* grasp and friction messages refused so far (the old grasp kept) */
    uint64_t friction_estimates; /* friction estimates applied to the grasp in force */
} slipguard_status;

/* "slipguard::FrictionEstimate", estimator -> guard (280 bytes, version 5): per contact the
 * estimated mu and its standard deviation (NaN mu: nothing learned of that contact); the
 * guard lowers the contact's mu range bottom to mu - 2 sigma where that is lower. */
typedef struct slipguard_friction_estimate {
    uint32_t version;
    uint32_t n_contacts;     /* the grasp's contact count */
    uint64_t seq;
    uint64_t grasp_revision; /* Status.grasp_revision of the grasp it is about */
    double mu[SLIPGUARD_MAX_CONTACTS];
    double sigma[SLIPGUARD_MAX_CONTACTS];
} slipguard_friction_estimate;

/* One contact of a grasp message, in the object frame B. */
typedef struct slipguard_grasp_contact {
    double position[3];  /* m */
    double normal[3];    /* unit, pointing into the object */
    double mu[2];        /* [lo, hi], 0 < lo <= hi; the guard keeps every mu in it safe */
    double torsion[2];   /* mu_r [lo, hi] (m), 0 <= lo <= hi; [0, 0] = point contact */
    double normal_force; /* N, > 0; INFINITY = resting contact */
} slipguard_grasp_contact;

/* "slipguard::Grasp", anyone -> guard, when the grasp changes (1552 bytes, version 5):
 * the object and its contacts, replacing the grasp file's (the robot and the pyramid edges
 * stay the sidecar's). Built off the cycle, swapped in between two cycles. */
typedef struct slipguard_grasp {
    uint32_t version;
    uint32_t n_contacts; /* 1..SLIPGUARD_MAX_CONTACTS */
    uint64_t seq;
    uint64_t revision;   /* > 0, larger than any sent before; Status.grasp_revision */
    double mass;         /* kg */
    double inertia[6];   /* ixx, iyy, izz, ixy, ixz, iyz about the COM in B (kg m^2) */
    double mount_translation[3]; /* B's origin (the COM) in the flange frame (m) */
    double mount_rotation[4];    /* unit quaternion w, x, y, z */
    double torque_scale; /* m, > 0; 0 = keep the sidecar's */
    slipguard_grasp_contact contacts[SLIPGUARD_MAX_CONTACTS];
} slipguard_grasp;

_Static_assert(sizeof(slipguard_joint_state) == 192, "JointState size");
_Static_assert(sizeof(slipguard_status) == 152, "Status size");
_Static_assert(sizeof(slipguard_friction_estimate) == 24 + 16 * SLIPGUARD_MAX_CONTACTS, "FrictionEstimate size");
_Static_assert(sizeof(slipguard_grasp) == 144 + 88 * SLIPGUARD_MAX_CONTACTS, "Grasp size");
_Static_assert(offsetof(slipguard_corrected, flags) == 56 + 3 * SLIPGUARD_H * SLIPGUARD_DOF * 8, "Corrected.flags");

/* ---- libslipguard_robot: the robot side of the services (link -lslipguard_robot) ----
 * The library owns the robot's plan, publishes JointState and Lookahead over iceoryx2,
 * reads Corrected and Status, and returns the setpoint to command every tick: the guard's
 * when it is live and valid, the plan's otherwise, and a jerk-limited blend between the
 * two -- never a step. The same code as `slipguard sim` (rt/src/robot_side.rs). None blocks.
 * Every 10 ticks it also copies the corrected horizon it is executing onto
 * PREFIX/executing (payload slipguard_corrected), from which a restarted sidecar takes the
 * correction in progress over; a robot loop written without this library should do the
 * same (docs/protocol.md, "Restarts"), or a restarted guard only knows the robot's joint state.
 * After slipguard_robot_open the only allocations are iceoryx2's own, 48 bytes per publish
 * (two per tick, a third every 10th), freed on send; the setpoint selection allocates
 * nothing. */

#define SLIPGUARD_ROBOT_OK 0
#define SLIPGUARD_ROBOT_BAD_ARGUMENT (-1)
#define SLIPGUARD_ROBOT_IPC (-2)
#define SLIPGUARD_ROBOT_PANIC (-3)

typedef struct SlipguardRobot slipguard_robot;

/* Zero fields take the defaults: step 1, horizon 1024, silent after 20 ticks. */
typedef struct slipguard_robot_options {
    uint32_t lookahead_step;
    uint32_t horizon;
    uint64_t silent_ticks;
} slipguard_robot_options;

enum slipguard_setpoint_source {
    SLIPGUARD_FROM_GUARD = 0,
    SLIPGUARD_FROM_PLAN = 1,
    SLIPGUARD_BLEND_TO_GUARD = 2,
    SLIPGUARD_BLEND_TO_PLAN = 3
};

typedef struct slipguard_setpoint {
    double q[SLIPGUARD_DOF];   /* rad */
    double dq[SLIPGUARD_DOF];  /* rad/s */
    double ddq[SLIPGUARD_DOF]; /* rad/s^2 */
    uint32_t source;           /* enum slipguard_setpoint_source */
    uint32_t modified;         /* 1: the guard modified it */
    uint32_t guard_silent;     /* 1: no fresh valid Corrected for silent_ticks */
    uint32_t _pad;
} slipguard_setpoint;

typedef struct slipguard_robot_stats {
    uint64_t samples, from_guard, from_plan, blended, modified;
    uint64_t corrected_taken, corrected_refused, blends, guard_lost;
    uint64_t lag_ns;
    /* Ticks more than one tick after the last (the robot's clock moved on by 2 ms or more),
     * and the ticks lost in them (commands the control box extrapolated). */
    uint64_t late_ticks, lost_ticks;
    /* Setpoints not sent because they were already late (slipguard_robot_not_sent). */
    uint64_t unsent_ticks;
} slipguard_robot_stats;

/* What the setpoint selector did so far (slipguard_robot_get_follow_stats): ticks, blends
 * and ticks blending, times the guard went silent; blends rebased on the control box's own
 * history (the last setpoint's claimed dq/ddq were not a jerk-limited continuation of the
 * commands the box had, after lost or unsent ticks); blend ticks without a Ruckig move; late
 * ticks and the ticks lost in them; the longest tick (ns); repeated ticks; unsent setpoints. */
typedef struct slipguard_follow_stats {
    uint64_t ticks, blends, blend_ticks, guard_lost, rebased_blends, blend_failures;
    uint64_t late_ticks, lost_ticks, longest_tick_ns, repeated_ticks, unsent_ticks;
} slipguard_follow_stats;

/* The plan: n rows of 7 doubles each (row-major), one row per tick of dt_ns, on a Panda.
 * opts may be NULL. Returns NULL with a message in err (err_len bytes) on failure. */
slipguard_robot *slipguard_robot_open(const char *prefix, const char *node_name,
                                      const double *q, const double *dq, const double *ddq,
                                      size_t n, uint64_t dt_ns,
                                      const slipguard_robot_options *opts, char *err,
                                      size_t err_len);
/* The same on another robot: robot = "panda" or "fr3" (NULL: the Panda), or the path of a
 * grasp file, whose robot (a URDF's, with the file's [limits]) is used. The robot side
 * checks the guard's Corrected against that robot's joint limits and keeps its blends
 * within them -- open an FR3 with "fr3", or a Corrected the FR3 allows (e.g. q5 faster than
 * the Panda's 2.61 rad/s) is refused. A 6-joint arm (e.g. a UR5e) still passes 7 doubles
 * per row, the seventh 0, and every payload carries it so: see SLIPGUARD_DOF. An unknown
 * name, a bad grasp file or a seventh slot that is not 0 returns NULL with a message in
 * err. */
slipguard_robot *slipguard_robot_open_on(const char *robot, const char *prefix,
                                         const char *node_name, const double *q,
                                         const double *dq, const double *ddq, size_t n,
                                         uint64_t dt_ns, const slipguard_robot_options *opts,
                                         char *err, size_t err_len);
void slipguard_robot_close(slipguard_robot *robot);
/* When the plan's first row is due (ns, CLOCK_MONOTONIC). Set it before the first tick:
 * until then the plan is due at 0, long past, so a tick commands the plan's last pose, and a
 * start set afterwards makes the robot blend back across the whole plan (wait for the guard
 * with slipguard_robot_guard_seen without ticking, as rt/examples/c/robot_loop.c does). */
int slipguard_robot_set_plan_start(slipguard_robot *robot, uint64_t t_plan_ns);
/* 1 once a guard status has arrived, 0 before. */
int slipguard_robot_guard_seen(slipguard_robot *robot);
/* One tick at the robot's time t_ns: the setpoint to command now. A libfranka loop passes
 * its start (CLOCK_MONOTONIC) plus the sum of readOnce's Durations; a tick 2 ms or more after
 * the last means lost commands, which the control box extrapolated at frozen acceleration,
 * and the setpoint continues from there. */
int slipguard_robot_tick(slipguard_robot *robot, uint64_t t_ns, slipguard_setpoint *out);
/* The setpoint the last tick returned was not sent: it was already late (the robot's next
 * state was out), and the control box drops a late command and extrapolates that tick at
 * frozen acceleration; the next tick continues from there. A loop that finds itself a tick
 * behind before writeOnce skips the write and calls this. */
int slipguard_robot_not_sent(slipguard_robot *robot);
/* 1 when the plan's last row has been executed by t_ns. */
int slipguard_robot_done(const slipguard_robot *robot, uint64_t t_ns);
int slipguard_robot_get_stats(const slipguard_robot *robot, slipguard_robot_stats *out);
int slipguard_robot_get_follow_stats(const slipguard_robot *robot, slipguard_follow_stats *out);
/* 1 and the guard's last status in out, or 0 when none has arrived. */
int slipguard_robot_last_status(const slipguard_robot *robot, slipguard_status *out);
uint64_t slipguard_now_ns(void);
void slipguard_sleep_until(uint64_t t_ns);

#endif
