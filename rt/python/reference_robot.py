"""A robot written from docs/protocol.md alone: iceoryx2 from PyPI and ctypes, nothing of
slipguard's. It plays a joint plan at 1 kHz against a running `slipguard sidecar`.

    python rt/python/reference_robot.py --prefix slipguard --trajectory plan.csv \\
        --log executed.csv --summary summary.json

The plan is a joint CSV of 6 or 7 joints (t, q1..qN, dq1..dqN, ddq1..ddqN); a 6-joint arm
rides in the payloads' 7 slots with the seventh at 0.

Each tick, as the page says: it publishes its joint state (the setpoint it commands now) and
its plan from its next tick on (plan time t + dt - lag_ns, never starting before the last one),
takes the newest valid Corrected,
and executes the Corrected sample for now (the previous Corrected when the newest does not
cover now, else its plan at t - lag_ns). It holds the plan's first pose for --preroll-ms
before the plan starts, and keeps ticking past the plan's end until the guard's stream has
brought it to the plan's last pose. Its clock is CLOCK_MONOTONIC, one tick a millisecond.

Writes the executed trajectory (a joint CSV with q, dq, ddq at every tick from the plan's
start) and a JSON summary (ticks, where the setpoints came from, the guard's last state).
Exit 0 when it ran to the end, 2 for bad input, 3 when the services could not be opened.
"""
import argparse
import csv
import ctypes
import json
import math
import sys
import time

H = 1024
DOF = 7
VERSION = 5
J7 = ctypes.c_double * DOF
HJ = J7 * H


def _named(name):
    def wrap(cls):
        cls.type_name = classmethod(lambda c: name)
        return cls
    return wrap


@_named("slipguard::JointState")
class JointState(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("_pad", ctypes.c_uint32),
                ("seq", ctypes.c_uint64), ("t_ns", ctypes.c_uint64),
                ("q", J7), ("dq", J7), ("ddq", J7)]


@_named("slipguard::Lookahead")
class Lookahead(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("len", ctypes.c_uint32),
                ("seq", ctypes.c_uint64), ("t0_ns", ctypes.c_uint64),
                ("dt_ns", ctypes.c_uint64), ("revision", ctypes.c_uint64),
                ("changed_from", ctypes.c_uint32), ("_pad", ctypes.c_uint32),
                ("q", HJ), ("dq", HJ), ("ddq", HJ)]


@_named("slipguard::Corrected")
class Corrected(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("len", ctypes.c_uint32),
                ("seq", ctypes.c_uint64), ("source_seq", ctypes.c_uint64),
                ("t0_ns", ctypes.c_uint64), ("dt_ns", ctypes.c_uint64),
                ("state", ctypes.c_uint32), ("_pad", ctypes.c_uint32),
                ("lag_ns", ctypes.c_int64),
                ("q", HJ), ("dq", HJ), ("ddq", HJ), ("flags", ctypes.c_uint8 * H)]


@_named("slipguard::Status")
class Status(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("state", ctypes.c_uint32),
                ("seq", ctypes.c_uint64), ("cycle", ctypes.c_uint64), ("t_ns", ctypes.c_uint64),
                ("last_cycle_ns", ctypes.c_uint64), ("max_cycle_ns", ctypes.c_uint64),
                ("overruns", ctypes.c_uint64), ("min_margin", ctypes.c_double),
                ("first_violation_ns", ctypes.c_int64), ("corrections", ctypes.c_uint64),
                ("rejected_inputs", ctypes.c_uint64), ("lag_ns", ctypes.c_int64),
                ("skipped_ticks", ctypes.c_uint64), ("off_clock_lookaheads", ctypes.c_uint64),
                ("off_stream_ticks", ctypes.c_uint64), ("grasp_revision", ctypes.c_uint64),
                ("grasp_build_ns", ctypes.c_uint64), ("grasp_refused", ctypes.c_uint64),
                ("friction_estimates", ctypes.c_uint64)]


STATES = ["OK", "CORRECTED", "UNRESOLVED", "STALE_INPUT", "BAD_INPUT"]
# The page's service table: name, payload, subscriber buffer.
SERVICES = {"joint_state": (JointState, 4), "lookahead": (Lookahead, 2),
            "corrected": (Corrected, 2), "status": (Status, 16)}
MAX_LAG_NS = 10_000_000_000
# Faults the robot can inject (the failure table's classes): a NaN in the lookahead, a
# lookahead position past joint 4's upper limit, a len past the capacity, seq 5 back, seq
# jumping 1000 ahead, the joint state's time 5 s ahead, no lookahead, a NaN in the joint state.
# And breaches of the contract the guard reports (not faults it refuses): no joint state on
# every other tick, a lookahead on a clock 50 ms ahead, the plan executed instead of the
# guard's sample.
FAULTS = ["nan-lookahead", "limit-lookahead", "len-lookahead", "seq-back", "seq-forward",
          "time-jump", "stale-lookahead", "nan-joint-state"]
BREACHES = ["skip-ticks", "off-clock-lookahead", "ignore-guard"]


def read_plan(path):
    """A joint CSV of 6 or 7 joints (t, q1..qN, dq1..dqN, ddq1..ddqN): its spacing, joint
    count and the samples on 7 slots (a 6-joint arm's seventh at exactly 0, as the page
    says)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = [h.strip() for h in rows[0]]
    dof = (len(head) - 1) // 3
    want = ["t"] + [f"{g}{k}" for g in ("q", "dq", "ddq") for k in range(1, dof + 1)]
    if dof not in (6, 7) or head != want:
        raise ValueError(f"{path}: line 1: expected t,q1..qN,dq1..dqN,ddq1..ddqN for 6 or 7 "
                         f"joints, found {','.join(head)}")
    data = [[float(x) for x in r] for r in rows[1:] if r]
    dt = data[1][0] - data[0][0]
    pad = [0.0] * (DOF - dof)
    cols = [[r[1 + g * dof:1 + (g + 1) * dof] + pad for r in data] for g in range(3)]
    return dt, dof, cols[0], cols[1], cols[2]


def valid(c, last_seq):
    """The page's checks of a Corrected's header (the values are checked per sample, as they
    are executed: see finite)."""
    if c.version != VERSION or c.len > H or c.dt_ns == 0 or c.seq == last_seq:
        return False
    return 0 <= c.lag_ns <= MAX_LAG_NS


def finite(sp):
    return sp is not None and all(math.isfinite(x) for v in sp for x in v)


def sample_at(c, t_ns):
    """The Corrected's sample for robot time t_ns, or None when it does not cover it."""
    if c is None or c.len == 0 or t_ns < c.t0_ns:
        return None
    off = t_ns - c.t0_ns
    i, rem = divmod(off, c.dt_ns)
    if i >= c.len or (rem and i + 1 >= c.len):
        return None
    if rem == 0:
        return list(c.q[i]), list(c.dq[i]), list(c.ddq[i])
    # Between samples: quintic Hermite of the two neighbours.
    h = c.dt_ns * 1e-9
    s = rem / c.dt_ns
    out = ([], [], [])
    for k in range(DOF):
        p0, v0, a0 = c.q[i][k], c.dq[i][k] * h, c.ddq[i][k] * h * h
        p1, v1, a1 = c.q[i + 1][k], c.dq[i + 1][k] * h, c.ddq[i + 1][k] * h * h
        s2, s3 = s * s, s * s * s
        s4, s5 = s3 * s, s3 * s2
        pos = ((1 - 10 * s3 + 15 * s4 - 6 * s5) * p0 + (s - 6 * s3 + 8 * s4 - 3 * s5) * v0
               + 0.5 * (s2 - 3 * s3 + 3 * s4 - s5) * a0 + 0.5 * (s3 - 2 * s4 + s5) * a1
               + (-4 * s3 + 7 * s4 - 3 * s5) * v1 + (10 * s3 - 15 * s4 + 6 * s5) * p1)
        vel = ((-30 * s2 + 60 * s3 - 30 * s4) * p0 + (1 - 18 * s2 + 32 * s3 - 15 * s4) * v0
               + 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4) * a0
               + 0.5 * (3 * s2 - 8 * s3 + 5 * s4) * a1
               + (-12 * s2 + 28 * s3 - 15 * s4) * v1 + (30 * s2 - 60 * s3 + 30 * s4) * p1)
        acc = ((-60 * s + 180 * s2 - 120 * s3) * p0 + (-36 * s + 96 * s2 - 60 * s3) * v0
               + 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3) * a0
               + 0.5 * (6 * s - 24 * s2 + 20 * s3) * a1
               + (-24 * s + 84 * s2 - 60 * s3) * v1 + (60 * s - 180 * s2 + 120 * s3) * p1)
        out[0].append(pos)
        out[1].append(vel / h)
        out[2].append(acc / (h * h))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default="slipguard")
    ap.add_argument("--trajectory", required=True)
    ap.add_argument("--horizon", type=int, default=H, help="lookahead samples (2 to 1024)")
    ap.add_argument("--preroll-ms", type=int, default=300)
    ap.add_argument("--wait-guard-ms", type=int, default=5000)
    ap.add_argument("--fault", choices=FAULTS + BREACHES,
                    help="inject a fault into the messages while the guard is busy, or break "
                         "the contract (tests)")
    ap.add_argument("--fault-at-ms", type=int, default=0, help="from the plan's t = 0 (ms)")
    ap.add_argument("--fault-ticks", type=int, default=4)
    ap.add_argument("--fault-until-refused", type=int, default=0, metavar="MAX_TICKS",
                    help="go on with the fault past --fault-ticks until the guard's Status "
                         "counts a refused input, for at most MAX_TICKS ticks in all: the "
                         "guard reads the newest message a cycle, so a robot or guard late by "
                         "the fault's few ticks would otherwise never show it one (tests)")
    ap.add_argument("--log")
    ap.add_argument("--summary")
    args = ap.parse_args()
    try:
        dt, dof, pq, pdq, pddq = read_plan(args.trajectory)
    except (OSError, ValueError, IndexError) as e:
        print(f"reference_robot: {e}", file=sys.stderr)
        return 2
    dt_ns = int(round(dt * 1e9))
    n = len(pq)
    if not 2 <= args.horizon <= H or n < 2:
        print(f"reference_robot: --horizon: expected 2 to {H} (and a plan of 2 samples or "
              f"more), found {args.horizon} ({n} samples)", file=sys.stderr)
        return 2

    import iceoryx2 as iox2
    try:
        node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
        ports = {}
        for name, (t, buf) in SERVICES.items():
            svc = (node.service_builder(iox2.ServiceName.new(f"{args.prefix}/{name}"))
                   .publish_subscribe(t).max_publishers(4).max_subscribers(8)
                   .subscriber_max_buffer_size(buf).history_size(0)
                   .enable_safe_overflow(True).open_or_create())
            ports[name] = svc
        pub_js = ports["joint_state"].publisher_builder().create()
        pub_la = ports["lookahead"].publisher_builder().create()
        sub_c = ports["corrected"].subscriber_builder().create()
        sub_s = ports["status"].subscriber_builder().create()
    except Exception as e:  # iceoryx2's errors are plain exceptions
        print(f"reference_robot: the services under {args.prefix}: {e}", file=sys.stderr)
        return 3

    def now():
        return time.clock_gettime_ns(time.CLOCK_MONOTONIC)

    status = None
    t_wait = now() + args.wait_guard_ms * 1_000_000
    while status is None and now() < t_wait:
        s = sub_s.receive()
        if s is not None:
            status = Status.from_buffer_copy(s.payload().contents)
        time.sleep(0.001)

    # The plan as three flat arrays, copied into one reused lookahead each tick.
    # A plan that ends at rest (speeds within 1e-6 rad/s, accelerations within 1e-4 rad/s^2)
    # goes on as its last pose at rest (a full horizon to the end).
    at_rest = all(abs(x) <= 1e-6 for x in pdq[-1]) and all(abs(x) <= 1e-4 for x in pddq[-1])
    pad = H if at_rest else 0
    ext = (pq + [pq[-1]] * pad, pdq + [[0.0] * DOF] * pad, pddq + [[0.0] * DOF] * pad)
    flat = [(ctypes.c_double * (DOF * (n + pad)))(*[x for r in m for x in r]) for m in ext]
    la = Lookahead(version=VERSION, dt_ns=dt_ns)
    held = prev = None
    last_seq = None
    lag = 0
    js_seq = la_seq = 0
    t0 = now()
    t_plan = t0 + args.preroll_ms * 1_000_000
    ticks = from_guard = from_plan = fault_tick = 0
    states_seen = set()
    last_first = 0
    executed = []
    t = t0
    plan_end_ns = None
    fault_from = t_plan + args.fault_at_ms * 1_000_000

    refused_before = None  # the guard's refused inputs when the fault began
    fault_over = False

    def fault_now(tt):
        """The fault of the tick at tt, if one is injected then."""
        nonlocal refused_before, fault_over
        k = (tt - fault_from) // dt_ns
        if not args.fault or k < 0 or fault_over:
            return None
        refused = status.rejected_inputs if status is not None else 0
        if refused_before is None:
            refused_before = refused
        if k < args.fault_ticks:
            return args.fault
        if k < args.fault_until_refused and refused == refused_before:
            return args.fault
        fault_over = True
        return None
    while True:
        t += dt_ns
        ahead = (t - now()) * 1e-9
        if ahead > 3e-4:
            time.sleep(ahead - 2.5e-4)
        while now() < t:
            pass
        # The newest valid Corrected.
        while True:
            s = sub_c.receive()
            if s is None:
                break
            c = Corrected.from_buffer_copy(s.payload().contents)
            if valid(c, last_seq):
                prev, held, last_seq = held, c, c.seq
                lag = max(lag, c.lag_ns)
        while True:
            s = sub_s.receive()
            if s is None:
                break
            status = Status.from_buffer_copy(s.payload().contents)
            if status.state < len(STATES):
                states_seen.add(STATES[status.state])
        # The sample for now.
        sp = sample_at(held, t)
        if not finite(sp):
            sp = sample_at(prev, t)
        if not finite(sp):
            sp = None
        fault = fault_now(t)
        if fault == "ignore-guard":
            sp = None
        if sp is not None:
            from_guard += int(t >= t_plan)
        else:
            i = (t - t_plan - lag) // dt_ns if t >= t_plan + lag else -1
            i = min(max(i, 0), n - 1)
            rest = [0.0] * DOF
            sp = (pq[i], pdq[i] if 0 <= i < n - 1 else rest, pddq[i] if 0 <= i < n - 1 else rest)
            if t < t_plan:
                sp = (pq[0], rest, rest)
            from_plan += int(t >= t_plan)
        ticks += 1
        fault_tick += int(t >= fault_from)
        js = JointState(version=VERSION, seq=js_seq, t_ns=t, q=J7(*sp[0]), dq=J7(*sp[1]),
                        ddq=J7(*sp[2]))
        if fault == "time-jump":
            js.t_ns = t + 5_000_000_000
        elif fault == "nan-joint-state":
            js.q[0] = float("nan")
        if fault != "skip-ticks" or fault_tick % 2:
            js_seq += 1
            js.seq = js_seq
            pub_js.send_copy(js)
        # The plan from the next tick on, on the plan clock.
        first = max(0, (t + dt_ns - t_plan - lag) // dt_ns)
        # Sample 0's time never goes back, also when the lag grows faster than a tick.
        first = min(max(first, last_first), n - 2)
        last_first = first
        m = args.horizon if at_rest else min(args.horizon, n - first)
        la_seq += 1
        if fault == "seq-forward" and fault_tick == 1:
            la_seq += 1000
        la.len, la.seq, la.t0_ns = m, la_seq, t_plan + first * dt_ns
        if fault == "off-clock-lookahead":
            la.t0_ns += 50_000_000
        row = ctypes.sizeof(J7)
        for dst, src in ((la.q, flat[0]), (la.dq, flat[1]), (la.ddq, flat[2])):
            ctypes.memmove(ctypes.addressof(dst), ctypes.addressof(src) + first * row, m * row)
        if fault == "nan-lookahead":
            la.dq[m // 2][0] = float("nan")
        elif fault == "limit-lookahead":
            la.q[m // 2][3] = 10.0
        elif fault == "len-lookahead":
            la.len = H + 1
        elif fault == "seq-back":
            la.seq = la_seq - 5
        if fault != "stale-lookahead":
            pub_la.send_copy(la)
        if t >= t_plan:
            executed.append((t - t_plan, sp))
        # The end: past the plan's last sample on the robot's clock, at its last pose.
        if t >= t_plan + lag + (n - 1) * dt_ns:
            if plan_end_ns is None:
                plan_end_ns = t
            at_end = max(abs(a - b) for a, b in zip(sp[0], pq[-1])) < 1e-9
            if at_end or t > plan_end_ns + 2_000_000_000:
                break
    summary = {"ticks": ticks, "samples": n, "from_guard": from_guard, "from_plan": from_plan,
               "lag_ns": lag, "guard_seen": status is not None,
               "guard_last_state": STATES[status.state] if status and status.state < 5 else None,
               "guard_corrections": status.corrections if status else 0,
               "guard_rejected_inputs": status.rejected_inputs if status else 0,
               "guard_skipped_ticks": status.skipped_ticks if status else 0,
               "guard_off_clock_lookaheads": status.off_clock_lookaheads if status else 0,
               "guard_off_stream_ticks": status.off_stream_ticks if status else 0,
               "guard_states_seen": sorted(states_seen)}
    if args.log:
        with open(args.log, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t"] + [f"{g}{k}" for g in ("q", "dq", "ddq") for k in range(1, dof + 1)])
            for tt, sp in executed:
                w.writerow([repr(tt * 1e-9)] + [repr(x) for v in sp for x in list(v)[:dof]])
    text = json.dumps(summary, indent=2)
    print(text)
    if args.summary:
        with open(args.summary, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
