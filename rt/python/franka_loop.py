"""slipguard on a real Franka control loop: libfranka's 1 kHz joint-position loop through
pylibfranka, with the robot side of the guard's services (libslipguard_robot, through ctypes)
deciding every command.

    python rt/python/franka_loop.py --lib target/release/libslipguard_robot.so \\
        --robot-ip 172.16.0.2 --trajectory task1/trajectory.csv --robot fr3

Needs a running `slipguard sidecar --grasp GRASP.toml` with the same prefix (without one the
plan is played as it is, after --wait-guard-ms). The arm first moves to the plan's first pose
(a quintic of --move-s seconds from the commanded position q_d), holds it for --preroll-ms, then
plays the plan, all of it through the robot side (the guard checks the move too): each tick's
time is the robot's — the sum of the `Duration`s libfranka's readOnce returns, 2 ms or more
after a lost command — and the command is the setpoint slipguard_robot_tick returns for that
time (the guard's corrected sample, the plan's, or a jerk-limited blend). The robot side knows
what the control box does with a lost command (it extrapolates it at frozen acceleration) and
continues from there. A command not ready within --send-within-ms of its state's arrival is
late (the next state is out; the box would drop it): it is not sent, and the robot side is
told so (slipguard_robot_not_sent). Run it at real-time priority (--rt-priority, or
--realtime, libfranka's kEnforce on a real-time kernel): franka-sim applies a late answer
after lost ticks over the whole gap (the robot drops it), and the next command then trips a
discontinuity reflex.

Prints a JSON summary (ticks, late ticks, lost ticks, where the setpoints came from, the
guard's state and corrections, the lowest control_command_success_rate, the reflex if any)
and, with --log, writes the commanded trajectory at every 1 ms cycle of the robot (the lost
ones as the control box extrapolated them) as a joint CSV that `slipguard analyze` reads.
Exits 0 when the motion finished without a reflex, 1 when the robot stopped it, 2 for bad
input.
"""
import argparse
import csv
import ctypes
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from client import FollowStats, RobotStats, Setpoint, STATE_NAMES, SOURCES, load  # noqa: E402
from slipguard_msgs import DOF, Status  # noqa: E402

DT_NS = 1_000_000
# A readOnce that returned sooner than this had its state waiting (the loop is behind).
WAITED_NS = 100_000


def read_plan(path):
    """The joint trajectory of a slipguard joint CSV (t, q1..q7[, dq1..dq7, ddq1..ddq7]):
    rows of q, dq, ddq; derivatives by central differences when the file has none."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file, expected a header t,q1,...,q7")
    head = [h.strip() for h in rows[0]]
    need = ["t"] + [f"q{k}" for k in range(1, 8)]
    if head[:8] != need:
        raise ValueError(f"{path}: line 1: expected the header {','.join(need)}[,dq1..,ddq1..], "
                         f"found {','.join(head)}")
    data = []
    for i, r in enumerate(rows[1:], start=2):
        try:
            data.append([float(x) for x in r])
        except ValueError as e:
            raise ValueError(f"{path}: line {i}: {e}") from None
        if len(data[-1]) != len(head):
            raise ValueError(f"{path}: line {i}: expected {len(head)} values, found {len(r)}")
    if len(data) < 2:
        raise ValueError(f"{path}: expected at least 2 samples, found {len(data)}")
    dt = data[1][0] - data[0][0]
    if abs(dt - DT_NS * 1e-9) > 1e-9:
        raise ValueError(f"{path}: the time step is {dt} s; a Franka loop needs 0.001 s")
    q = [r[1:8] for r in data]
    if len(head) >= 22:
        dq = [r[8:15] for r in data]
        ddq = [r[15:22] for r in data]
    else:
        n = len(q)

        def diff(x):
            return [[(x[min(i + 1, n - 1)][k] - x[max(i - 1, 0)][k]) /
                     ((min(i + 1, n - 1) - max(i - 1, 0)) * dt) for k in range(7)]
                    for i in range(n)]
        dq = diff(q)
        ddq = diff(dq)
    return q, dq, ddq


def quintic_move(q0, q1, duration):
    """A rest-to-rest quintic from q0 to q1 at every 1 ms tick: rows of q, dq, ddq."""
    n = max(1, int(round(duration * 1000)))
    T = n * DT_NS * 1e-9
    q, dq, ddq = [], [], []
    for i in range(n + 1):
        s = i / n
        b = s ** 3 * (10 - 15 * s + 6 * s * s)
        db = 30 * s * s * (1 - s) ** 2 / T
        ddb = 60 * s * (1 - s) * (1 - 2 * s) / T ** 2
        q.append([a + (c - a) * b for a, c in zip(q0, q1)])
        dq.append([(c - a) * db for a, c in zip(q0, q1)])
        ddq.append([(c - a) * ddb for a, c in zip(q0, q1)])
    return q, dq, ddq


class CommandLog:
    """The commanded positions at every 1 ms cycle of the robot: the ones sent, and for
    each lost cycle the command the control box substituted (constant acceleration,
    ``v += a dt; q += v dt`` on the backward differences)."""

    def __init__(self):
        self.t, self.q, self.extrapolated = [], [], 0

    def _extrapolation(self):
        if len(self.q) >= 3:
            h0, h1, h2 = self.q[-1], self.q[-2], self.q[-3]
            return [3 * a - 3 * b + c for a, b, c in zip(h0, h1, h2)]
        return list(self.q[-1])

    def sent(self, t_ns, q, cycles):
        for _ in range(max(0, cycles - 1)):
            self.t.append(self.t[-1] + DT_NS)
            self.q.append(self._extrapolation())
            self.extrapolated += 1
        self.t.append(t_ns)
        self.q.append(list(q))

    def not_sent(self):
        """The last command logged was not sent: the box extrapolated that cycle."""
        if len(self.q) >= 2:
            self.q.pop()
            self.q.append(self._extrapolation())
            self.extrapolated += 1

    def worst_steps(self, v_max, a_max, j_max):
        """The largest first, second and third backward differences of the commanded
        positions, as fractions of the limits (what the control box checks)."""
        h = DT_NS * 1e-9
        worst = [0.0, 0.0, 0.0]
        for i in range(3, len(self.q)):
            for k in range(7):
                x = [self.q[i - m][k] for m in range(4)]
                v = (x[0] - x[1]) / h
                a = (x[0] - 2 * x[1] + x[2]) / h ** 2
                j = (x[0] - 3 * x[1] + 3 * x[2] - x[3]) / h ** 3
                worst[0] = max(worst[0], abs(v) / v_max[k])
                worst[1] = max(worst[1], abs(a) / a_max[k])
                worst[2] = max(worst[2], abs(j) / j_max[k])
        return worst

    def write(self, path, t0_ns):
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t"] + [f"q{k}" for k in range(1, 8)])
            for t, q in zip(self.t, self.q):
                w.writerow([repr((t - t0_ns) * 1e-9)] + [repr(x) for x in q])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lib", required=True, help="path of libslipguard_robot.so")
    ap.add_argument("--robot-ip", default="127.0.0.1")
    ap.add_argument("--trajectory", required=True, help="joint CSV at 1 ms (slipguard's format)")
    ap.add_argument("--robot", default="fr3", help="panda or fr3 (the robot side's limits)")
    ap.add_argument("--prefix", default="slipguard")
    ap.add_argument("--move-s", type=float, default=3.0, help="time to reach the first pose (s)")
    ap.add_argument("--preroll-ms", type=int, default=300)
    ap.add_argument("--wait-guard-ms", type=int, default=3000)
    ap.add_argument("--no-guard", action="store_true",
                    help="command the plan itself (the same loop without slipguard)")
    ap.add_argument("--realtime", action="store_true",
                    help="require a real-time kernel (libfranka's kEnforce)")
    ap.add_argument("--rt-priority", type=int, default=0, metavar="P",
                    help="run the loop at SCHED_FIFO priority P (1-99; what libfranka's kEnforce "
                         "does on a real-time kernel; 0: leave the scheduling as it is)")
    ap.add_argument("--late-every", type=int, default=0, metavar="N",
                    help="commissioning: be --late-ms late on every N-th tick of the plan, so "
                         "that the control box loses that command (0: never)")
    ap.add_argument("--late-ms", type=float, default=1.5)
    ap.add_argument("--send-within-ms", type=float, default=0.9,
                    help="a command not ready this long after its state arrived is late (the "
                         "next state is out, the control box drops it) and is not sent")
    ap.add_argument("--log", help="write the commanded trajectory here (joint CSV)")
    ap.add_argument("--summary", help="write the summary here (JSON) as well as to stdout")
    args = ap.parse_args()
    try:
        q, dq, ddq = read_plan(args.trajectory)
    except (OSError, ValueError) as e:
        print(f"franka_loop: {e}", file=sys.stderr)
        return 2
    if not 0 <= args.rt_priority <= 99:
        print(f"franka_loop: --rt-priority: expected 0 to 99, found {args.rt_priority}",
              file=sys.stderr)
        return 2
    sched_fifo = False
    if args.rt_priority:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
            sched_fifo = True
        except OSError as e:
            print(f"franka_loop: SCHED_FIFO {args.rt_priority} refused ({e}); the loop runs "
                  "at normal priority", file=sys.stderr)
    import pylibfranka as franka

    lib = load(args.lib)
    lib.slipguard_robot_get_stats.argtypes = [ctypes.c_void_p, ctypes.POINTER(RobotStats)]
    n = len(q)
    cfg = franka.RealtimeConfig.kEnforce if args.realtime else franka.RealtimeConfig.kIgnore
    robot = franka.Robot(args.robot_ip, cfg)
    # The robot side plays the move to the first pose (from where the robot's command is,
    # q_d: the measured q lags it a little) and the hold before the plan as part of its plan,
    # so that every command, lost ticks and all, comes from it.
    mq, mdq, mddq = quintic_move(list(robot.read_once().q_d), q[0], args.move_s)
    hold = args.preroll_ms
    lead = len(mq) + hold
    rest = [0.0] * 7
    full = (mq + [q[0]] * hold + q, mdq + [rest] * hold + dq, mddq + [rest] * hold + ddq)
    flat = [(ctypes.c_double * (7 * len(m)))(*[x for row in m for x in row]) for m in full]
    err = ctypes.create_string_buffer(512)
    robot_side = lib.slipguard_robot_open_on(
        args.robot.encode(), args.prefix.encode(), b"franka-loop", flat[0], flat[1], flat[2],
        len(full[0]), DT_NS, None, err, len(err))
    if not robot_side:
        print(f"franka_loop: {err.value.decode()}", file=sys.stderr)
        return 2
    summary = {"trajectory": args.trajectory, "samples": n, "guard": not args.no_guard,
               "sched_fifo_priority": args.rt_priority if sched_fifo else None}

    guard_seen = False
    if not args.no_guard:
        t_wait = lib.slipguard_now_ns() + args.wait_guard_ms * 1_000_000
        while lib.slipguard_now_ns() < t_wait:
            if lib.slipguard_robot_guard_seen(robot_side) == 1:
                guard_seen = True
                break
            lib.slipguard_sleep_until(lib.slipguard_now_ns() + 1_000_000)
    summary["guard_seen"] = guard_seen

    log = CommandLog()
    send_within_ns = int(args.send_within_ms * 1e6)
    ticks = late = longest = unsent = 0
    fresh_ns = fresh_t = None
    lowest_rate = rate = None
    durations = {}
    sp = Setpoint()
    t_ns = t0 = wall0 = lib.slipguard_now_ns()
    # The robot's first tick is the full plan's first sample; the given plan starts `lead`
    # ticks later.
    lib.slipguard_robot_set_plan_start(robot_side, t0 + DT_NS)
    plan_start = t0 + DT_NS + lead * DT_NS
    at_first_pose = False
    reflex = None
    control = robot.start_joint_position_control(franka.ControllerMode.JointImpedance)
    try:
        while True:
            call_ns = lib.slipguard_now_ns()
            st, d = control.readOnce()
            read_ns = lib.slipguard_now_ns()
            step = max(1, int(round(d.to_sec() * 1000))) * DT_NS
            t_ns += step
            ticks += 1
            cycles = step // DT_NS
            # When the state arrived: as readOnce returned if it waited for it; if the state
            # was already there (the loop is behind), the robot sends one a tick, so it came
            # (robot time since) after the last one we waited for — and not after we got it.
            if read_ns - call_ns >= WAITED_NS or fresh_ns is None:
                arrived_ns, fresh_ns, fresh_t = read_ns, read_ns, t_ns
            else:
                arrived_ns = min(read_ns, fresh_ns + (t_ns - fresh_t))
            durations[cycles] = durations.get(cycles, 0) + 1
            if ticks > 1:
                late += int(cycles > 1)
                longest = max(longest, step)
            rate = st.control_command_success_rate
            if t_ns >= plan_start:
                # Over the last 100 commands: read from the plan's start on.
                lowest_rate = rate if lowest_rate is None else min(lowest_rate, rate)
            if not at_first_pose and t_ns >= plan_start - hold * DT_NS:
                at_first_pose = True
                print(f"franka_loop: at the first pose; the plan starts in {hold} ms",
                      file=sys.stderr, flush=True)
            lib.slipguard_robot_tick(robot_side, t_ns, ctypes.byref(sp))
            cmd_q = list(sp.q)
            if args.no_guard:
                i = min((t_ns - t0 - DT_NS) // DT_NS, len(full[0]) - 1)
                cmd_q = list(full[0][i])
            finished = lib.slipguard_robot_done(robot_side, t_ns) == 1
            log.sent(t_ns, cmd_q, cycles if log.q else 1)
            if args.late_every and t_ns >= plan_start \
                    and ticks % args.late_every == 0:
                time.sleep(args.late_ms * 1e-3)
            cmd = franka.JointPositions(cmd_q)
            cmd.motion_finished = bool(finished)
            if lib.slipguard_now_ns() - arrived_ns > send_within_ns and len(log.q) >= 2:
                # Late: the robot's next state is (about to be) out, so the control box would
                # drop this command and extrapolate the tick. Not sending it keeps the box's
                # history and the robot side's the same (franka-sim, which applies a late
                # command over the whole gap before it, would otherwise judge the next ones
                # against it and stop the robot), and the next readOnce brings the newest
                # state.
                lib.slipguard_robot_not_sent(robot_side)
                log.not_sent()
                unsent += 1
                continue
            control.writeOnce(cmd)
            if finished:
                break
    except franka.ControlException as e:
        reflex = str(e)
    stats = RobotStats()
    lib.slipguard_robot_get_stats(robot_side, ctypes.byref(stats))
    follow = FollowStats()
    lib.slipguard_robot_get_follow_stats(robot_side, ctypes.byref(follow))
    status = Status()
    have_status = lib.slipguard_robot_last_status(robot_side, ctypes.byref(status)) == 1
    lib.slipguard_robot_close(robot_side)
    summary.update({
        "reflex": reflex,
        "ticks": ticks,
        "late_ticks": late,
        "unsent_commands": unsent,
        "longest_tick_ms": longest / 1e6,
        "tick_ms_histogram": {str(c): m for c, m in sorted(durations.items())},
        "robot_time_s": (t_ns - t0) * 1e-9,
        "wall_time_s": (lib.slipguard_now_ns() - wall0) * 1e-9,
        "control_command_success_rate_min": lowest_rate,
        "control_command_success_rate_last": rate,
        "setpoints": {f: getattr(stats, f) for f, _ in RobotStats._fields_},
        "follower": {f: getattr(follow, f) for f, _ in FollowStats._fields_},
        "commanded_cycles": len(log.q),
        "extrapolated_cycles": log.extrapolated,
        "guard_last_state": STATE_NAMES.get(status.state, status.state) if have_status else None,
        "guard_corrections": status.corrections if have_status else 0,
        "sources": SOURCES,
    })
    if args.log and log.q:
        log.write(args.log, plan_start)
    text = json.dumps(summary, indent=2)
    print(text)
    if args.summary:
        with open(args.summary, "w") as f:
            f.write(text)
    return 1 if reflex else 0


if __name__ == "__main__":
    sys.exit(main())
