"""Runs franka-sim, the FCI server with the robot's reflexes, on loopback.

    FR3_MJCF=fr3.xml python rt/python/franka_sim/server.py

The FR3 (FCI version 10) on 127.0.0.1:1337 (libfranka's fixed port: one server, one client at
a time), with both enforcement switches on: a commanded signal past the FCI's position,
velocity, acceleration or jerk limits aborts the motion with the robot's own reflex
(`--enforce-motion-limits`), and 20 lost commands in a row with
communication_constraints_violation (`--enforce-comm-constraints`). No gripper server.
Runs until SIGTERM or SIGINT; a client may connect once the port accepts connections.
"""
import logging
import signal
import sys

from franka_sim.franka_sim_server import FrankaSimServer


def main():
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
