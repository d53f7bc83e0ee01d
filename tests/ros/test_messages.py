"""The robots' generated message classes carry the upstream md5sums; ROS imports from .venv without
shadowing the venv's own packages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sim.robot_backends import ros_available

pytestmark = pytest.mark.skipif(not ros_available(), reason="ROS 1 is not installed (scripts/setup.sh installs it)")

#: md5sums of the upstream definitions: JointCommand and EndpointState as a real Baxter checks them (issue 14),
#: the other baxter_core_msgs computed by genpy from Rethink's baxter_common release 1.2.0 files, RTJointVel,
#: Hold and JointMove as in barrett-ros-pkg's generated code
UPSTREAM_MD5 = {
    ("baxter_core_msgs.msg", "JointCommand"): "19bfec8434dd568ab3c633d187c36f2e",
    ("baxter_core_msgs.msg", "EndpointState"): "44bea01d596ff699fa1447bec34167ac",
    ("baxter_core_msgs.msg", "AssemblyState"): "356d9dd237ce73b2667da9235f541933",
    ("baxter_core_msgs.msg", "EndEffectorCommand"): "c003234e90416f2ca02ac7837c42cbb7",
    ("baxter_core_msgs.msg", "EndEffectorState"): "ade777f069d738595bc19e246b8ec7a0",
    ("baxter_core_msgs.msg", "EndEffectorProperties"): "21b83773ab9a35216d11e427573c76cc",
    ("wam_msgs.msg", "RTJointVel"): "9b1dee67c9ae4d5adf87be09d4bf02ef",
    ("wam_srvs.srv", "Hold"): "797a139a4299aebd587b00a7001c67f7",
    ("wam_srvs.srv", "JointMove"): "e2a0e438b445b98def0f0ba6a2a85f58",
}


def test_generated_classes_carry_the_upstream_md5sums(tmp_path):
    from dressbot.ros.messages import generate

    # generate afresh into an empty directory and import from there, in a clean interpreter
    generate(tmp_path)
    code = ("import sys, json, importlib; sys.path.insert(0, sys.argv[1]); "
            "print(json.dumps({m + '/' + c: getattr(importlib.import_module(m), c)._md5sum "
            "for m, c in json.loads(sys.argv[2])}))")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path), json.dumps(list(UPSTREAM_MD5))],
                         check=True, capture_output=True, text=True).stdout
    got = json.loads(out)
    assert got == {f"{m}/{c}": md5 for (m, c), md5 in UPSTREAM_MD5.items()}


def test_constants_and_types_as_upstream():
    from dressbot.ros.messages import ensure_messages

    ensure_messages()
    from baxter_core_msgs.msg import EndEffectorCommand, JointCommand

    assert (JointCommand.POSITION_MODE, JointCommand.VELOCITY_MODE, JointCommand.TORQUE_MODE) == (1, 2, 3)
    assert JointCommand._type == "baxter_core_msgs/JointCommand"
    assert (EndEffectorCommand.CMD_GRIP, EndEffectorCommand.CMD_RELEASE) == ("grip", "release")


def test_ros_imports_in_the_venv_without_shadowing_its_packages():
    constraints = Path(__file__).resolve().parents[2] / "constraints.txt"
    pinned = next(line.split("==")[1].strip() for line in constraints.read_text().splitlines()
                  if line.startswith("numpy=="))
    code = ("import json, numpy, yaml, rospy, rosbag, genpy, sys; print(json.dumps({'numpy': numpy.__version__, "
            "'numpy_file': numpy.__file__, 'yaml_file': yaml.__file__, 'rospy_file': rospy.__file__, "
            "'prefix': sys.prefix}))")
    info = json.loads(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                                     text=True).stdout)
    assert info["numpy"] == pinned
    assert not info["numpy_file"].startswith("/usr/lib/python3")
    assert not info["yaml_file"].startswith("/usr/lib/python3")
    if info["rospy_file"].startswith(info["prefix"]):  # linked by scripts/setup.sh (dressbot.ros.env)
        assert "/ros-site/" in info["rospy_file"]
