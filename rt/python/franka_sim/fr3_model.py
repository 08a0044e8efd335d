"""Makes the FR3 physics model franka-sim loads, offline, from the FR3 URDF its package ships.

    python rt/python/franka_sim/fr3_model.py OUT.xml      then: export FR3_MJCF=OUT.xml

franka-sim loads the MuJoCo Menagerie's FR3 by default, which robot_descriptions downloads on
first use; no machine here reaches that. The package's own `models/fr3.urdf` (the hand-less
arm libfranka serves) compiles in MuJoCo once its <visual>/<collision> mesh elements are
removed (their files are not in the package); the fixed links are kept as bodies, so the
flange (link8) is there. With no joint armature the joint-7 servo is unstable (it reaches
53 rad/s in the first tick), so every joint gets armature 0.1 kg·m² and damping 1 N·m·s/rad,
the order of the Menagerie model's. Self-collision monitoring is off in this model (no
collision geoms): these runs judge the motion reflexes, not collisions.
"""
import pathlib
import re
import sys

import franka_sim
import mujoco


def build(out):
    urdf = pathlib.Path(franka_sim.__file__).parent / "models" / "fr3.urdf"
    text = urdf.read_text()
    text = re.sub(r"<visual.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision.*?</collision>", "", text, flags=re.S)
    head = '<robot name="fr3">'
    if head not in text:
        raise SystemExit(f"{urdf}: expected {head!r}; another franka-sim layout?")
    text = text.replace(head, head + '<mujoco><compiler fusestatic="false"/></mujoco>', 1)
    spec = mujoco.MjSpec.from_string(text)
    for joint in spec.joints:
        joint.armature = 0.1
        joint.damping = 1.0
    model = spec.compile()
    if model.nq != 7:
        raise SystemExit(f"{urdf}: expected 7 joints, compiled {model.nq}")
    pathlib.Path(out).write_text(spec.to_xml())


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: fr3_model.py OUT.xml")
    build(sys.argv[1])
