/* A short C example against rt/include/slipguard.h: what a C or C++ robot loop (libfranka)
 * does with the payloads, without the transport. It builds a joint state and a lookahead
 * that hold the Panda at its ready pose, reads a Corrected the way a controller should (use
 * a sample only when its flags say it was checked), and writes the two messages' bytes to
 * stdout, so that rt/tests/layout.rs can check them against the Rust types byte for byte.
 *
 * On a real robot the same structs are loaned from and sent through iceoryx2's C or C++
 * bindings (iceoryx2-ffi), with the service names PREFIX/joint_state, PREFIX/lookahead,
 * PREFIX/corrected, PREFIX/status and the type names "slipguard::JointState", ... .
 *
 *   cc -std=c11 -Wall -Werror -I rt/include rt/examples/c/robot_side.c -o robot_side */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slipguard.h"

static const double Q_READY[SLIPGUARD_DOF] = {0.0, -0.7853981633974483, 0.0, -2.356194490192345,
                                              0.0, 1.5707963267948966, 0.7853981633974483};

/* The setpoint to command at sample i of a Corrected: the guard's when it checked it, else
 * the controller's own plan (the robot side decides). */
static const double *setpoint(const slipguard_corrected *c, uint32_t i, const double *plan) {
    if (c->version != SLIPGUARD_VERSION || i >= c->len || c->state == SLIPGUARD_STALE_INPUT ||
        (c->flags[i] & SLIPGUARD_FLAG_UNCHECKED))
        return plan;
    return c->q[i];
}

int main(void) {
    slipguard_joint_state js;
    memset(&js, 0, sizeof js);
    js.version = SLIPGUARD_VERSION;
    js.seq = 42;
    js.t_ns = 1000000000ull;
    memcpy(js.q, Q_READY, sizeof js.q);

    slipguard_lookahead *la = calloc(1, sizeof *la); /* 172 kB: not on the stack */
    slipguard_corrected *c = calloc(1, sizeof *c);
    if (!la || !c) return 1;
    la->version = SLIPGUARD_VERSION;
    la->len = 3;
    la->seq = 7;
    la->t0_ns = 1001000000ull;
    la->dt_ns = 2000000ull;
    for (uint32_t i = 0; i < la->len; i++) {
        memcpy(la->q[i], Q_READY, sizeof la->q[i]);
        la->dq[i][6] = 0.5 * i;
    }

    /* A Corrected that passed the plan through unchecked: the controller keeps its plan. */
    c->version = SLIPGUARD_VERSION;
    c->len = 1;
    c->state = SLIPGUARD_BAD_INPUT;
    c->flags[0] = SLIPGUARD_FLAG_UNCHECKED;
    if (setpoint(c, 0, la->q[0]) != la->q[0]) return 2;
    c->flags[0] = SLIPGUARD_FLAG_MODIFIED;
    c->state = SLIPGUARD_CORRECTED;
    if (setpoint(c, 0, la->q[0]) != c->q[0]) return 3;

    fwrite(&js, sizeof js, 1, stdout);
    fwrite(la, sizeof *la, 1, stdout);
    free(la);
    free(c);
    return 0;
}
