"""Runs franka-sim, the FCI server with the robot's reflexes, on loopback.

    FR3_MJCF=fr3.xml python rt/python/franka_sim/server.py

The FR3 (FCI version 10) on 127.0.0.1:1337 (libfranka's fixed port: one server, one client at
a time), with both enforcement switches on: a commanded signal past the FCI's position,
velocity, acceleration or jerk limits aborts the motion with the robot's own reflex
(`--enforce-motion-limits`), and 20 lost commands in a row with
communication_constraints_violation (`--enforce-comm-constraints`). No gripper server.
Runs until SIGTERM or SIGINT; a client may connect once the port accepts connections. Says
on stderr when franka-sim differences a command over more than one cycle, which the robot
never does (see note_long_differences).
"""
import logging
import signal
import sys

from franka_sim.franka_sim_server import FrankaSimServer

#: Printed (to stderr) when franka-sim differences a command over more than one cycle; see
#: note_long_differences.
LONG_DIFFERENCE_NOTE = "franka-sim differenced a command over"


def note_long_differences():
    """Says when franka-sim differences a command over more than one cycle.

    The robot applies one command per cycle and differences each against the one before,
    one cycle back, always; a lost command's cycle is its extrapolation. franka-sim, whose
    receive and publish threads can fall out of step on a loaded machine, differences over
    the interval it observed instead (`MotionLimitChecker.cycles_since_applied`). The main
    case: it applies a late answer, which the robot drops, undoing its extrapolation of the
    cycles since the last command it recorded, over that whole interval ("the one place
    this simulator's packet handling has to differ from the robot's"). The next command,
    one cycle later, is then differenced against a velocity averaged over the gap: a
    conforming stream accelerating at a shows (k + 1)/2 · a there, past the limit for
    a > 2/3 of it and k = 2. A reflex that follows is the simulator's, not the robot's.
    Observation only: nothing is changed."""
    try:
        from franka_sim.limits.checker import MotionLimitChecker
    except ImportError:
        return
    cycles_of = getattr(MotionLimitChecker, "_cycles_since_applied_locked", None)
    if cycles_of is None:
        return

    def cycles_noting(self, command):
        cycles = cycles_of(self, command)
        if cycles > 1:
            print(f"{LONG_DIFFERENCE_NOTE} {cycles} cycles (message "
                  f"{command.get('message_id', '?')})", file=sys.stderr, flush=True)
        return cycles

    MotionLimitChecker._cycles_since_applied_locked = cycles_noting


def main():
    note_long_differences()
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
