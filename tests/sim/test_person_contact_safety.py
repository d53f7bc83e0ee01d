"""The safety monitor stops the arm on robot-person contact, on the sensed force estimate.

Task limits are seed 000's: 15 N (baseline 1's stop criterion, §IV) and 5 N (the failure-state threshold of
Algorithm 1, §IV, here used as a stop limit); seed 001 states no force threshold. The outer bound is
ISO/TS 15066 Table A.2's quasi-static limit of the touched body region, applied whatever the task limit.
"""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.safety import ISO_TS_15066_QUASI_STATIC_FORCE_N, SafetyConfig, SafetyMonitor
from dressbot.control.wrench import WrenchEstimatorConfig
from dressbot.core.collision import PERSON_CONTYPE, ROBOT_CONTYPE
from dressbot.core.errors import SafetyStop
from dressbot.humans import Hand, Mannequin, SeatedUser, UpperBody
from dressbot.humans.body_regions import REGIONS, region_of_part
from dressbot.sim import SceneBuilder

from .contact_scenes import contact_force_on_gripper, press, press_scene


def _press_until_stop(name: str, safety: SafetyConfig, steps: int = 200, rate_m: float = 0.002):
    """Press until the monitor stops the arm; returns (event, true contact force [N] at the stop, the
    largest rise of the true force within one control period before it)."""
    robot = press_scene(name, WrenchEstimatorConfig(), safety, seed=5)
    forces = [0.0]
    with pytest.raises(SafetyStop):
        for _ in press(robot, steps, rate_m):
            forces.append(float(np.linalg.norm(contact_force_on_gripper(robot))))
    event = robot.world.safety_monitors["baxter"].stopped("left")
    assert event is not None
    return event, forces[-1], float(np.max(np.diff(forces)))


# the estimate errs by the stated model error (2 % of the arm's gravity torques ~ 2.5 N at the grasp
# point in this pose, friction < 1 N while moving) plus ~1 N of noise: 5 N bounds it (test_sensed_wrench)
ESTIMATE_ERROR_N = 5.0


@pytest.mark.parametrize("limit_n", [15.0, 5.0])
def test_task_limit_stops_on_the_hand(limit_n):
    event, force_n, rise_n = _press_until_stop("hand", SafetyConfig(force_limit_n=limit_n), rate_m=0.001)
    assert event.reason == "force_limit"
    # the trip is on the estimate of the last sample: the true force is the limit within the estimate's
    # error and one period's rise of the force
    assert limit_n - ESTIMATE_ERROR_N - rise_n <= force_n <= limit_n + ESTIMATE_ERROR_N + rise_n


@pytest.mark.parametrize("name, region", [("hand", "hand_finger"), ("mannequin", "face")])
def test_iso_body_region_limit_is_the_outer_bound(name, region):
    limit = ISO_TS_15066_QUASI_STATIC_FORCE_N[region]
    event, force_n, rise_n = _press_until_stop(name, SafetyConfig(force_limit_n=None))
    assert event.reason == "body_region_limit" and region in event.detail
    assert limit - ESTIMATE_ERROR_N - rise_n <= force_n <= limit + ESTIMATE_ERROR_N + rise_n


def test_a_wall_is_not_a_person():
    robot = press_scene("wall", WrenchEstimatorConfig(), SafetyConfig(force_limit_n=None), seed=5)
    peak = 0.0
    for _ in press(robot, 120, 0.002):  # no stop: no body region, no task limit
        peak = max(peak, float(np.linalg.norm(contact_force_on_gripper(robot))))
        assert robot.world.arm("left").person_contact_regions() == ()
    assert peak > max(ISO_TS_15066_QUASI_STATIC_FORCE_N.values()) / 2


def test_monitor_takes_the_lowest_limit_of_the_touched_regions():
    mon = SafetyMonitor(SafetyConfig(force_limit_n=None), {"a": np.full(1, -1.0)}, {"a": np.full(1, 1.0)},
                        {"a": np.full(1, 1.0)})
    q, qd, p = np.zeros(1), np.zeros(1), np.zeros(3)
    mon.filter("a", 0.0, q, qd, p, np.array([0.0, 0.0, 139.0]), ("hand_finger",))
    mon.filter("a", 0.0, q, qd, p, np.array([0.0, 0.0, 500.0]))  # no person contact: no limit
    with pytest.raises(SafetyStop, match="face"):
        mon.filter("a", 0.0, q, qd, p, np.array([0.0, 66.0, 0.0]), ("hand_finger", "face"))
    off = SafetyMonitor(SafetyConfig(force_limit_n=None, body_region_limits=False), {"a": np.full(1, -1.0)},
                        {"a": np.full(1, 1.0)}, {"a": np.full(1, 1.0)})
    off.filter("a", 0.0, q, qd, p, np.array([0.0, 66.0, 0.0]), ("face",))


def test_iso_table_covers_the_regions_of_the_models():
    assert set(ISO_TS_15066_QUASI_STATIC_FORCE_N) == set(REGIONS)
    # Table A.2 values the issue names
    for region, n in {"hand_finger": 140, "lower_arm_wrist": 160, "upper_arm_elbow": 150, "chest": 140,
                      "face": 65, "lower_leg": 130}.items():
        assert ISO_TS_15066_QUASI_STATIC_FORCE_N[region] == n


@pytest.mark.parametrize("model", [Hand(), Mannequin(), UpperBody(), SeatedUser()], ids=type)
def test_people_collide_with_the_robot_only(model):
    b = SceneBuilder(floor=True)
    b.add_robot("baxter")
    b.add_body_xml(model.mjcf())
    b.add_body_xml('<body name="proxy" mocap="true"><geom name="proxy" type="capsule" size="0.01 0.05" '
                   'contype="0" conaffinity="0"/></body>')
    m = b.build().model
    ct, ca = m.geom_contype, m.geom_conaffinity

    def collide(a, b):
        return bool((ct[a] & ca[b]) or (ct[b] & ca[a]))

    person = [g for g in range(m.ngeom) if ct[g] & PERSON_CONTYPE]
    robot = [g for g in range(m.ngeom) if ct[g] & ROBOT_CONTYPE]
    assert person and robot
    others = [g for g in range(m.ngeom) if g not in person and g not in robot]
    for g in person:
        assert region_of_part(m.geom(g).name) in REGIONS
        assert all(collide(g, r) for r in robot)
        assert not any(collide(g, h) for h in person + others)  # not itself, the floor, props, garments
    proxy = m.geom("proxy").id
    assert not any(collide(proxy, g) for g in range(m.ngeom))
