"""slipguard shared-memory payloads (layout version 5; docs/protocol.md)
as ctypes structures.

The same layout as rt/src/messages.rs (#[repr(C)]) and rt/include/slipguard.h; checked by
rt/tests/layout.rs. Native-endian; times in CLOCK_MONOTONIC ns; joints in rad, rad/s, rad/s².
"""
import ctypes

VERSION = 5
DOF = 7
H = 1024

OK, CORRECTED, UNRESOLVED, STALE_INPUT, BAD_INPUT = range(5)
FLAG_MODIFIED, FLAG_UNSAFE, FLAG_UNCHECKED, FLAG_HELD = 1, 2, 4, 8

_Joints = ctypes.c_double * DOF
_Horizon = (ctypes.c_double * DOF) * H


class JointState(ctypes.Structure):
    """slipguard::JointState, robot -> guard, every cycle (192 bytes)."""

    @staticmethod
    def type_name():
        """The iceoryx2 type name, as the Rust #[type_name]."""
        return "slipguard::JointState"

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t_ns", ctypes.c_uint64),
        ("q", _Joints),
        ("dq", _Joints),
        ("ddq", _Joints),
    ]


class Lookahead(ctypes.Structure):
    """slipguard::Lookahead: sample i is at t0_ns + i*dt_ns, i < len <= H."""

    @staticmethod
    def type_name():
        """The iceoryx2 type name, as the Rust #[type_name]."""
        return "slipguard::Lookahead"

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("len", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t0_ns", ctypes.c_uint64),
        ("dt_ns", ctypes.c_uint64),
        # version 3, optional: the plan's revision (0 = not given; the guard compares every
        # sample), and with a revision one more than the last: the first changed sample
        ("revision", ctypes.c_uint64),
        ("changed_from", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("q", _Horizon),
        ("dq", _Horizon),
        ("ddq", _Horizon),
    ]


class Corrected(ctypes.Structure):
    """slipguard::Corrected, guard -> robot."""

    @staticmethod
    def type_name():
        """The iceoryx2 type name, as the Rust #[type_name]."""
        return "slipguard::Corrected"

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("len", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("source_seq", ctypes.c_uint64),
        ("t0_ns", ctypes.c_uint64),
        ("dt_ns", ctypes.c_uint64),
        ("state", ctypes.c_uint32),
        ("_pad", ctypes.c_uint32),
        ("lag_ns", ctypes.c_int64),  # robot behind the plan clock at t0_ns; version 2
        ("q", _Horizon),
        ("dq", _Horizon),
        ("ddq", _Horizon),
        ("flags", ctypes.c_uint8 * H),
    ]


class Status(ctypes.Structure):
    """slipguard::Status, guard -> anyone, every cycle (152 bytes)."""

    @staticmethod
    def type_name():
        """The iceoryx2 type name, as the Rust #[type_name]."""
        return "slipguard::Status"

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("state", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("cycle", ctypes.c_uint64),
        ("t_ns", ctypes.c_uint64),
        ("last_cycle_ns", ctypes.c_uint64),
        ("max_cycle_ns", ctypes.c_uint64),
        ("overruns", ctypes.c_uint64),
        ("min_margin", ctypes.c_double),
        ("first_violation_ns", ctypes.c_int64),
        ("corrections", ctypes.c_uint64),
        ("rejected_inputs", ctypes.c_uint64),
        ("lag_ns", ctypes.c_int64),  # robot behind the plan clock now; version 2
        # contract breaches so far (version 4; docs/protocol.md "Contract checks")
        ("skipped_ticks", ctypes.c_uint64),
        ("off_clock_lookaheads", ctypes.c_uint64),
        ("off_stream_ticks", ctypes.c_uint64),
        # the grasp (version 5; docs/protocol.md "Grasp changes")
        ("grasp_revision", ctypes.c_uint64),
        ("grasp_build_ns", ctypes.c_uint64),
        ("grasp_refused", ctypes.c_uint64),
        ("friction_estimates", ctypes.c_uint64),
    ]


MAX_CONTACTS = 16


class GraspContact(ctypes.Structure):
    """One contact of a Grasp message, in the object frame B."""

    _fields_ = [
        ("position", ctypes.c_double * 3),  # m
        ("normal", ctypes.c_double * 3),  # unit, into the object
        ("mu", ctypes.c_double * 2),  # [lo, hi], 0 < lo <= hi
        ("torsion", ctypes.c_double * 2),  # mu_r [lo, hi] (m)
        ("normal_force", ctypes.c_double),  # N; inf = resting contact
    ]


class Grasp(ctypes.Structure):
    """slipguard::Grasp, anyone -> guard, when the grasp changes (1552 bytes)."""

    @staticmethod
    def type_name():
        """The iceoryx2 type name, as the Rust #[type_name]."""
        return "slipguard::Grasp"

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("n_contacts", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("revision", ctypes.c_uint64),  # > 0, increasing; Status.grasp_revision
        ("mass", ctypes.c_double),  # kg
        ("inertia", ctypes.c_double * 6),  # ixx iyy izz ixy ixz iyz about the COM in B
        ("mount_translation", ctypes.c_double * 3),  # m, in the flange frame
        ("mount_rotation", ctypes.c_double * 4),  # unit quaternion w x y z
        ("torque_scale", ctypes.c_double),  # m; 0 = keep the sidecar's
        ("contacts", GraspContact * MAX_CONTACTS),
    ]


class FrictionEstimate(ctypes.Structure):
    """slipguard::FrictionEstimate, estimator -> guard (280 bytes): per contact mu and its
    standard deviation (NaN mu: nothing learned)."""

    @staticmethod
    def type_name():
        """The iceoryx2 type name, as the Rust #[type_name]."""
        return "slipguard::FrictionEstimate"

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("n_contacts", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("grasp_revision", ctypes.c_uint64),
        ("mu", ctypes.c_double * MAX_CONTACTS),
        ("sigma", ctypes.c_double * MAX_CONTACTS),
    ]


TYPES = {
    "JointState": JointState,
    "Lookahead": Lookahead,
    "Corrected": Corrected,
    "Status": Status,
    "GraspContact": GraspContact,
    "Grasp": Grasp,
    "FrictionEstimate": FrictionEstimate,
}


def layouts():
    """{type name: (size, {field: offset})}, for layout checks."""
    return {
        name: (ctypes.sizeof(t), {f: getattr(t, f).offset for f, _ in t._fields_})
        for name, t in TYPES.items()
    }


if __name__ == "__main__":
    for name, (size, fields) in layouts().items():
        print(name, size, " ".join(f"{f}={o}" for f, o in fields.items()))
