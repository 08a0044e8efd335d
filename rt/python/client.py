"""Example slipguard client in Python: a robot that holds still at the Panda's ready pose,
publishes its joint state and a lookahead on the guard's iceoryx2 services, and reads the
guard's Corrected setpoints and Status back.

    python rt/python/client.py --prefix slipguard --cycles 400

Needs the `iceoryx2` package from PyPI (0.10) and a running `slipguard sidecar` with the
same prefix. Like any planner it follows the guard's lag (`Corrected.lag_ns`, layout
version 2): once the guard has slowed the plan down, the robot runs that far behind the
plan clock, so the lookahead starts at plan time `now - lag`. Prints a JSON summary; exits 0 when the guard answered with an OK status and a
corrected stream equal to the (safe) plan, 1 otherwise.
"""
import argparse
import ctypes
import json
import math
import os
import sys
import time

import iceoryx2 as iox2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slipguard_msgs import (  # noqa: E402
    BAD_INPUT, CORRECTED, DOF, FLAG_UNCHECKED, OK, STALE_INPUT, UNRESOLVED, VERSION,
    Corrected, JointState, Lookahead, Status,
)

Q_READY = [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4]
STATE_NAMES = {OK: "OK", CORRECTED: "CORRECTED", UNRESOLVED: "UNRESOLVED",
               STALE_INPUT: "STALE_INPUT", BAD_INPUT: "BAD_INPUT"}
DT_NS = 1_000_000
LEN = 512


def monotonic_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default="slipguard")
    ap.add_argument("--cycles", type=int, default=400)
    ap.add_argument("--period-ms", type=float, default=2.0)
    args = ap.parse_args()

    iox2.set_log_level(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)

    def service(name, t):
        sname = iox2.ServiceName.new(f"{args.prefix}/{name}")
        return node.service_builder(sname).publish_subscribe(t).open_or_create()

    js_pub = service("joint_state", JointState).publisher_builder().create()
    la_pub = service("lookahead", Lookahead).publisher_builder().create()
    c_sub = service("corrected", Corrected).subscriber_builder().create()
    s_sub = service("status", Status).subscriber_builder().create()

    js = JointState(version=VERSION)
    js.q[:] = Q_READY
    la = Lookahead(version=VERSION, len=LEN, dt_ns=DT_NS)
    for i in range(LEN):
        la.q[i][:] = Q_READY

    states = {}
    corrected_seen = 0
    matches = 0
    last_status = None
    last_corrected = None
    lag_ns = 0
    for k in range(args.cycles):
        now = monotonic_ns()
        js.seq, js.t_ns = k + 1, now
        js_pub.loan_uninit().write_payload(js).send()
        plan_now = now - lag_ns
        la.seq, la.t0_ns = k + 1, plan_now - plan_now % DT_NS
        la_pub.loan_uninit().write_payload(la).send()

        while True:
            s = s_sub.receive()
            if s is None:
                break
            st = s.payload().contents
            states[STATE_NAMES.get(st.state, str(st.state))] = \
                states.get(STATE_NAMES.get(st.state, str(st.state)), 0) + 1
            last_status = {f: getattr(st, f) for f, _ in Status._fields_}
        while True:
            c = c_sub.receive()
            if c is None:
                break
            cp = c.payload().contents
            corrected_seen += 1
            if cp.version == VERSION and 0 <= cp.lag_ns < 10_000_000_000:
                lag_ns = max(lag_ns, cp.lag_ns)
            n = cp.len
            same = n == LEN and all(
                cp.q[i][j] == Q_READY[j] and cp.flags[i] & FLAG_UNCHECKED == 0
                for i in (0, n // 2, n - 1) for j in range(DOF))
            matches += bool(same and cp.state == OK)
            last_corrected = {"seq": cp.seq, "source_seq": cp.source_seq, "len": n,
                              "state": STATE_NAMES.get(cp.state, str(cp.state)),
                              "t0_ns": cp.t0_ns, "dt_ns": cp.dt_ns, "lag_ns": cp.lag_ns}
        time.sleep(args.period_ms / 1e3)

    ok = states.get("OK", 0) > 0 and matches > 0
    print(json.dumps({"ok": ok, "cycles": args.cycles, "states": states,
                      "corrected_received": corrected_seen, "corrected_matching_plan": matches,
                      "last_status": last_status, "last_corrected": last_corrected}, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
