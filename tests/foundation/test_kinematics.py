"""FK of both robot models against an independent computation of the published kinematics."""

import math

import numpy as np
import pytest

from dressbot.core.transforms import matrix_from_quat
from dressbot.robots import get_robot
from dressbot.robots.kinematics import hand_pose


def _rpy(r, p, y):
    cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _T(xyz, rpy):
    T = np.eye(4)
    T[:3, :3] = _rpy(*rpy)
    T[:3, 3] = xyz
    return T


def _Rz(q):
    T = np.eye(4)
    T[:2, :2] = [[math.cos(q), -math.sin(q)], [math.sin(q), math.cos(q)]]
    return T


H = math.pi / 2
# the published Baxter joint origins (issue 2), typed here independently of dressbot.robots.baxter
BAXTER_CHAIN = [
    ((0.055695, 0, 0.011038), (0, 0, 0)),
    ((0.069, 0, 0.27035), (-H, 0, 0)),
    ((0.102, 0, 0), (H, 0, H)),
    ((0.069, 0, 0.26242), (-H, -H, 0)),
    ((0.10359, 0, 0), (H, 0, H)),
    ((0.01, 0, 0.2707), (-H, -H, 0)),
    ((0.115975, 0, 0), (H, 0, H)),
]
MOUNTS = {"left": ((0.024645, 0.219645, 0.118588), (0, 0, 0.7854)),
          "right": ((0.024645, -0.219645, 0.118588), (0, 0, -0.7854))}


def baxter_fk(arm, q):
    T = _T(*MOUNTS[arm])
    for (xyz, rpy), qi in zip(BAXTER_CHAIN, q, strict=True):
        T = T @ _T(xyz, rpy) @ _Rz(qi)
    return T @ _T((0, 0, 0.11355), (0, 0, 0))


def wam_fk(q):
    dh = [(-0.5, 0, 0), (0.5, 0, 0), (-0.5, 0.045, 0.55), (0.5, -0.045, 0), (-0.5, 0, 0.30), (0.5, 0, 0),
          (-0.5, 0, 0.0609)]
    T = np.eye(4)
    for (al, a, d), qi in zip(dh, q, strict=True):
        A = _Rz(qi)
        Tz = np.eye(4)
        Tz[2, 3] = d
        Tx = np.eye(4)
        Tx[0, 3] = a
        Rx = np.eye(4)
        Rx[1:3, 1:3] = [[math.cos(al * math.pi), -math.sin(al * math.pi)],
                        [math.sin(al * math.pi), math.cos(al * math.pi)]]
        T = T @ A @ Tz @ Tx @ Rx
    tool = np.eye(4)
    tool[1:3, 1:3] = [[0, -1], [1, 0]]  # Rx(pi/2)
    return T @ tool


def _random_q(robot, arm, rng):
    a = get_robot(robot).arm(arm)
    return np.array([rng.uniform(j.lower_rad, j.upper_rad) for j in a.joints])


@pytest.mark.parametrize("arm", ["left", "right"])
def test_baxter_fk_matches_published_chain(arm):
    rng = np.random.default_rng(3)
    for _ in range(8):
        q = _random_q("baxter", arm, rng)
        pose = hand_pose("baxter", q, arm=arm)
        T = baxter_fk(arm, q)
        np.testing.assert_allclose(pose["position"], T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(matrix_from_quat(pose["quaternion_wxyz"]), T[:3, :3], atol=1e-6)


def test_wam_fk_matches_dh_table():
    rng = np.random.default_rng(4)
    for _ in range(8):
        q = _random_q("wam", None, rng)
        pose = hand_pose("wam", q)
        T = wam_fk(q)
        np.testing.assert_allclose(pose["position"], T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(matrix_from_quat(pose["quaternion_wxyz"]), T[:3, :3], atol=1e-6)


def test_fk_rejects_joint_outside_limits():
    from dressbot.core.errors import InputError

    with pytest.raises(InputError, match="left_s1"):
        hand_pose("baxter", [0, 2.0, 0, 0, 0, 0, 0], arm="left")


def test_cli_fk_json(capsys):
    import json

    from dressbot.cli.main import main

    assert main(["robot", "fk", "wam", "--q", "0,0,0,0,0,0,0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["position"], [0.0, 0.0, 0.55 + 0.30 + 0.0609], atol=1e-9)
    assert len(out["quaternion_wxyz"]) == 4


def test_cli_fk_accepts_a_joint_vector_starting_with_a_negative_value(capsys):
    import json

    from dressbot.cli.main import join_negative_values, main

    q = [-0.5, 0.2, 0.0, 1.0, 0.0, 0.5, 0.0]
    assert main(["robot", "fk", "baxter", "--arm", "left", "--q", ",".join(map(str, q)), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["position"], hand_pose("baxter", q, arm="left")["position"], atol=1e-12)
    assert join_negative_values(["--q", "-1e-3,-2"]) == ["--q=-1e-3,-2"]
    assert join_negative_values(["--q", "-x"]) == ["--q", "-x"]  # not a number: left to argparse
    assert join_negative_values(["--json", "--q=-1"]) == ["--json", "--q=-1"]


def test_cli_fk_bad_input_is_one_clear_line(capsys):
    from dressbot.cli.main import main

    assert main(["robot", "fk", "baxter", "--arm", "left", "--q", "0,0,x"]) == 1
    err = capsys.readouterr().err
    assert "--q" in err and "Traceback" not in err
