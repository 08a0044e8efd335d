/* slipguard shared-memory payloads, layout version 1 (INTERFACES.md).
 * #[repr(C)] in Rust (rt/src/messages.rs); native-endian; times in CLOCK_MONOTONIC ns;
 * joints in rad, rad/s, rad/s². Checked against the Rust layout by rt/tests/layout.rs. */
#ifndef SLIPGUARD_H_INCLUDED
#define SLIPGUARD_H_INCLUDED

#include <stddef.h>
#include <stdint.h>

#define SLIPGUARD_VERSION 2u
#define SLIPGUARD_DOF 7
#define SLIPGUARD_H 1024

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
    SLIPGUARD_FLAG_UNCHECKED = 4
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

/* "slipguard::Status", guard -> anyone, every cycle (96 bytes). */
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
} slipguard_status;

_Static_assert(sizeof(slipguard_joint_state) == 192, "JointState size");
_Static_assert(sizeof(slipguard_status) == 96, "Status size");
_Static_assert(offsetof(slipguard_corrected, flags) == 56 + 3 * SLIPGUARD_H * SLIPGUARD_DOF * 8, "Corrected.flags");

#endif
