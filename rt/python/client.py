"""Example slipguard robot in Python, over the robot-side library libslipguard_robot (the
same code as `slipguard sim` and the C library, through ctypes): a robot that holds still at
the Panda's ready pose for a while, then swings joint 1 a little, ticking at 1 kHz on
absolute deadlines. The library publishes its joint state and lookahead, reads the guard's
Corrected and Status, and returns the setpoint to command (the guard's when it is live and
valid, the plan's otherwise, blended, never a step).

    python rt/python/client.py --lib target/release/libslipguard_robot.so --prefix slipguard

Needs a running `slipguard sidecar` with the same prefix. Prints a JSON summary; exits 0
when the guard answered with OK and the commanded setpoints came from its stream without a
step past the robot's limits (the Panda's, or the FR3's with --robot fr3), 1 otherwise.

Another robot: --robot names it as slipguard_robot_open_on does (a grasp file for a URDF
arm), --start gives its start pose (its joint count: 6 for a UR5e), --limits its velocity,
acceleration and jerk limits for the step check. A 6-joint plan rides in the payloads' 7
slots with the seventh 0 (DOF in slipguard_msgs.py); the setpoints must come back so.
"""
import argparse
import ctypes
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slipguard_msgs import (  # noqa: E402
    BAD_INPUT, CORRECTED, DOF, OK, STALE_INPUT, UNRESOLVED, Status,
)

Q_READY = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]
# Joint velocity, acceleration and jerk limits of the built-in robots (src/robot/panda.rs,
# src/robot/fr3.rs), for the step check below.
LIMITS = {
    "panda": ([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61], [15, 7.5, 10, 12.5, 15, 20, 20],
              [7500, 3750, 5000, 6250, 7500, 10000, 10000]),
    "fr3": ([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26], [10] * 7, [5000] * 7),
}
STATE_NAMES = {OK: "OK", CORRECTED: "CORRECTED", UNRESOLVED: "UNRESOLVED",
               STALE_INPUT: "STALE_INPUT", BAD_INPUT: "BAD_INPUT"}
SOURCES = ["guard", "plan", "blend_to_guard", "blend_to_plan"]
DT_NS = 1_000_000

_Joints = ctypes.c_double * DOF


class Setpoint(ctypes.Structure):
    """slipguard_setpoint (rt/include/slipguard.h)."""
    _fields_ = [("q", _Joints), ("dq", _Joints), ("ddq", _Joints), ("source", ctypes.c_uint32),
                ("modified", ctypes.c_uint32), ("guard_silent", ctypes.c_uint32),
                ("_pad", ctypes.c_uint32)]


class RobotStats(ctypes.Structure):
    """slipguard_robot_stats (rt/include/slipguard.h)."""
    _fields_ = [(f, ctypes.c_uint64) for f in (
        "samples", "from_guard", "from_plan", "blended", "modified", "corrected_taken",
        "corrected_refused", "blends", "guard_lost", "lag_ns", "late_ticks", "lost_ticks",
        "unsent_ticks")]


class FollowStats(ctypes.Structure):
    """slipguard_follow_stats (rt/include/slipguard.h)."""
    _fields_ = [(f, ctypes.c_uint64) for f in (
        "ticks", "blends", "blend_ticks", "guard_lost", "rebased_blends", "blend_failures",
        "late_ticks", "lost_ticks", "longest_tick_ns", "repeated_ticks", "unsent_ticks")]


def load(path):
    lib = ctypes.CDLL(path)
    lib.slipguard_robot_open.restype = ctypes.c_void_p
    lib.slipguard_robot_open.argtypes = [
        ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_double),
        ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double), ctypes.c_size_t,
        ctypes.c_uint64, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t]
    lib.slipguard_robot_open_on.restype = ctypes.c_void_p
    lib.slipguard_robot_open_on.argtypes = [ctypes.c_char_p] + \
        lib.slipguard_robot_open.argtypes
    for name, args in [("set_plan_start", [ctypes.c_uint64]), ("guard_seen", []),
                       ("tick", [ctypes.c_uint64, ctypes.POINTER(Setpoint)]),
                       ("done", [ctypes.c_uint64]), ("not_sent", []),
                       ("get_stats", [ctypes.POINTER(RobotStats)]),
                       ("get_follow_stats", [ctypes.POINTER(FollowStats)]),
                       ("last_status", [ctypes.POINTER(Status)])]:
        f = getattr(lib, "slipguard_robot_" + name)
        f.restype = ctypes.c_int
        f.argtypes = [ctypes.c_void_p] + args
    lib.slipguard_robot_close.argtypes = [ctypes.c_void_p]
    lib.slipguard_now_ns.restype = ctypes.c_uint64
    lib.slipguard_sleep_until.argtypes = [ctypes.c_uint64]
    return lib


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lib", required=True, help="path of libslipguard_robot.so")
    ap.add_argument("--prefix", default="slipguard")
    ap.add_argument("--hold-ms", type=int, default=300)
    ap.add_argument("--swing-ms", type=int, default=1000)
    ap.add_argument("--swing-joint", type=int, default=1, help="joint that swings (1 to 7)")
    ap.add_argument("--swing-rad", type=float, default=0.05)
    ap.add_argument("--robot", default=None,
                    help="panda, fr3 or a grasp file: open with slipguard_robot_open_on "
                         "(default: slipguard_robot_open, the Panda)")
    ap.add_argument("--start", default=None,
                    help="start pose, comma-separated rad (default: the Panda's ready pose); "
                         "its length is the robot's joint count")
    ap.add_argument("--limits", default=None,
                    help="VMAX,AMAX,JMAX for every joint, for the step check (needed for a "
                         "robot that is not built in)")
    args = ap.parse_args()
    lib = load(args.lib)
    start = [float(x) for x in args.start.split(",")] if args.start else Q_READY
    joints = len(start)
    if not 6 <= joints <= DOF:
        ap.error(f"--start: expected 6 or 7 joint values, found {joints}")
    if args.limits:
        v, a, j = (float(x) for x in args.limits.split(","))
        V_MAX, A_MAX, J_MAX = [v] * DOF, [a] * DOF, [j] * DOF
    elif (args.robot or "panda") in LIMITS:
        V_MAX, A_MAX, J_MAX = LIMITS[args.robot or "panda"]
    else:
        ap.error("--limits: needed for a robot that is not built in")
    start = start + [0.0] * (DOF - joints)

    # The plan: at rest, then a joint swings with a smooth (C2) start and end.
    n = args.hold_ms + args.swing_ms
    q, dq, ddq = (ctypes.c_double * (7 * n))(), (ctypes.c_double * (7 * n))(), \
        (ctypes.c_double * (7 * n))()
    T = args.swing_ms * 1e-3
    for i in range(n):
        t = max(0, i - args.hold_ms) * 1e-3
        # s(u) = u^3 (10 - 15u + 6u^2): zero velocity and acceleration at both ends.
        u = min(t / T, 1.0)
        s = u ** 3 * (10 - 15 * u + 6 * u * u)
        ds = 30 * u * u * (1 - u) ** 2 / T
        dds = 60 * u * (1 - u) * (1 - 2 * u) / T / T
        for j in range(7):
            a = args.swing_rad if j == args.swing_joint - 1 else 0.0
            q[7 * i + j] = start[j] + a * s
            dq[7 * i + j] = a * ds
            ddq[7 * i + j] = a * dds
    err = ctypes.create_string_buffer(512)
    if args.robot is None:
        robot = lib.slipguard_robot_open(args.prefix.encode(), b"slipguard-python-robot", q,
                                         dq, ddq, n, DT_NS, None, err, len(err))
    else:
        robot = lib.slipguard_robot_open_on(args.robot.encode(), args.prefix.encode(),
                                            b"slipguard-python-robot", q, dq, ddq, n, DT_NS,
                                            None, err, len(err))
    if not robot:
        print(json.dumps({"ok": False, "error": err.value.decode()}))
        return 1
    t = lib.slipguard_now_ns()
    for _ in range(5000):
        if lib.slipguard_robot_guard_seen(robot) == 1:
            break
        t += DT_NS
        lib.slipguard_sleep_until(t)
    t0 = lib.slipguard_now_ns() + DT_NS
    lib.slipguard_robot_set_plan_start(robot, t0 + 100 * DT_NS)
    sp, prev, st = Setpoint(), None, Status()
    sources, states = {}, {}
    worst = [0.0, 0.0, 0.0]
    ticks, unused_nonzero = 0, 0
    t = t0
    while not lib.slipguard_robot_done(robot, t):
        lib.slipguard_sleep_until(t)
        if lib.slipguard_robot_tick(robot, t, ctypes.byref(sp)) != 0:
            print(json.dumps({"ok": False, "error": "tick failed"}))
            return 1
        ticks += 1
        name = SOURCES[sp.source] if sp.source < 4 else str(sp.source)
        sources[name] = sources.get(name, 0) + 1
        if lib.slipguard_robot_last_status(robot, ctypes.byref(st)) == 1:
            k = STATE_NAMES.get(st.state, str(st.state))
            states[k] = states.get(k, 0) + 1
        # The unused slots of a 6-joint robot stay 0.
        unused_nonzero += any(v[j] != 0.0 for v in (sp.q, sp.dq, sp.ddq)
                              for j in range(joints, DOF))
        if prev is not None:
            for j in range(joints):
                worst[0] = max(worst[0], abs(sp.q[j] - prev[0][j]) / (V_MAX[j] * 1e-3))
                worst[1] = max(worst[1], abs(sp.dq[j] - prev[1][j]) / (A_MAX[j] * 1e-3))
                worst[2] = max(worst[2], abs(sp.ddq[j] - prev[2][j]) / (J_MAX[j] * 1e-3))
        prev = (list(sp.q), list(sp.dq), list(sp.ddq))
        t += DT_NS
    stats = RobotStats()
    lib.slipguard_robot_get_stats(robot, ctypes.byref(stats))
    last = {f: getattr(st, f) for f, _ in Status._fields_}
    lib.slipguard_robot_close(robot)
    summary = {f: getattr(stats, f) for f, _ in RobotStats._fields_}
    ok = states.get("OK", 0) > 0 and sources.get("guard", 0) > 0 and max(worst) <= 1.0 \
        and unused_nonzero == 0
    print(json.dumps({"ok": ok, "ticks": ticks, "sources": sources, "states": states,
                      "worst_step": worst, "unused_slot_nonzero": unused_nonzero,
                      "stats": summary, "last_status": last}, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
