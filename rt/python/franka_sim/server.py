"""Runs franka-sim, the FCI server with the robot's reflexes, on loopback.

    FR3_MJCF=fr3.xml python rt/python/franka_sim/server.py

The FR3 (FCI version 10) on 127.0.0.1:1337 (libfranka's fixed port: one server, one client at
a time), with both enforcement switches on: a commanded signal past the FCI's position,
velocity, acceleration or jerk limits aborts the motion with the robot's own reflex
(`--enforce-motion-limits`), and 20 lost commands in a row with
communication_constraints_violation (`--enforce-comm-constraints`). No gripper server.
Runs until SIGTERM or SIGINT; a client may connect once the port accepts connections. Says
on stderr when franka-sim applies a late answer over more than one cycle, which the robot
does not do (see note_late_answers).
"""
import logging
import signal
import sys

from franka_sim.franka_sim_server import FrankaSimServer

#: Printed (to stderr) when franka-sim applies a late answer over more than one cycle; see
#: note_late_answers.
LATE_ANSWER_NOTE = "franka-sim applied a late answer over"


def note_late_answers():
    """Says when franka-sim applies a late answer over more than one cycle.

    The robot drops a command that misses its 1 ms cycle and extrapolates that cycle;
    franka-sim applies it, undoing its extrapolation of the cycles since the last command it
    recorded, over that whole interval (its `MotionLimitChecker.rewind_extrapolation`, "the
    one place this simulator's packet handling has to differ from the robot's"). After lost
    cycles that interval is longer than one, and the next command, one cycle later, is then
    differenced against a velocity averaged over the gap: a conforming stream accelerating
    at a shows (k + 1)/2 · a there, past the limit for a > 2/3 of it and k = 2. It happens
    when the server or the client is stalled (a loaded or starved machine), and a reflex that
    follows it is the simulator's, not the robot's. Observation only: nothing is changed."""
    try:
        from franka_sim.limits.checker import MotionLimitChecker
    except ImportError:
        return
    absorb = getattr(MotionLimitChecker, "absorb_command", None)
    if absorb is None:
        return

    def absorb_noting(self, command, *args, fresh=True, **kwargs):
        if not fresh:
            try:
                mid = int(command.get("message_id", 0))
                snap = getattr(self, "_gap_snapshot", None)
                first, last = getattr(self, "_gap_first_id", None), getattr(self, "_gap_last_id", None)
                if snap is not None and first is not None and first <= mid <= last:
                    cycles = mid - int(snap["applied_id"] or 0)
                    if cycles > 1:
                        print(f"{LATE_ANSWER_NOTE} {cycles} cycles (message {mid})",
                              file=sys.stderr, flush=True)
            except (KeyError, TypeError, ValueError):
                pass
        return absorb(self, command, *args, fresh=fresh, **kwargs)

    MotionLimitChecker.absorb_command = absorb_noting


def main():
    note_late_answers()
    logging.basicConfig(level=logging.WARNING, stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    server = FrankaSimServer(host="127.0.0.1", enable_gripper=False,
                             enforce_comm_constraints=True, enforce_motion_limits=True)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        server.start()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()


if __name__ == "__main__":
    main()
