"""Sleeveless jacket: two armholes, each a short compliant tube sliding along the arm (seed 003, §III-C).

The robot holds the jacket by its two shoulder areas.  Each armhole is a ring hanging
``armhole_drop_m`` below the gripper that holds that side.  The right armhole must first come around
the user's right hand (the user reaches into it; entry by :func:`~dressbot.garments.tube.ring_enters_tip`),
then slides from the hand over the forearm and the upper arm to the shoulder as the right gripper moves
(:func:`~dressbot.garments.tube.slide_opening` on the chain of arm capsules, hand -> forearm -> upper arm).
The left arm is dressed by the user pulling it back into the left armhole.  Friction, the misalignment of
the pull and the fit decide whether the armhole slides, sticks (the gripper force rises past the
"caught" limit) or slides off.

:class:`JacketGarment` is the jacket as a world-stepped garment
(:class:`~dressbot.sim.interfaces.GarmentCoupling`): registered with ``robot.sim.add_garment``, it reads
the grippers after every world step, slides the right armhole and returns its force on the right
gripper; the user's hand enters an armhole when the user moves (the body's pose changes), never
because task code says so.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_in_range, check_positive
from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule, vector_norm
from dressbot.garments.tube import SlideResult, TubeParams, project_on_capsule, slide_opening

if TYPE_CHECKING:
    from dressbot.sim.interfaces import GripperState

F64 = NDArray[np.float64]

__all__ = [
    "ARMHOLE_POINT_ON_UPPER_ARM",
    "ArmChainSource",
    "ArmholeState",
    "JacketGarment",
    "JacketParams",
    "advance_armhole",
    "armhole_centre",
]

#: where an armhole sits on the upper arm when the arm is in it: this fraction of the way from the
#: shoulder to the elbow (near the armpit)
ARMHOLE_POINT_ON_UPPER_ARM = 0.35


@dataclass(frozen=True)
class JacketParams:
    """Mechanics of the sleeveless jacket.

    Attributes:
        armhole_radius_m: rest radius of an armhole [m] (armhole circumference ~0.47 m for a medium
            sleeveless jacket/vest -> 0.075 m).
        armhole_band_m: width of the armhole band, the tube length that carries the load [m].
        hoop_stiffness_n_per_m2: k_h of the band [N/m^2] (loose armhole: only matters on a thick arm).
        axial_stiffness_n_per_m: stretch stiffness between the gripper and the armhole [N/m] (woven
            fabric over ~0.3 m of jacket: ~300 N/m).
        friction_coefficient: fabric on clothing, mu (sampled per trial in 0.3-0.6, GARMENTS.md).
        weight_drag_n: axial drag of the jacket's own weight and the fabric bunching on the arm [N]
            (a ~0.4 kg jacket, half its weight pressing the band on the arm, times mu).
        armhole_drop_m: the armhole ring centre hangs this far below the gripper holding that side [m].
        caught_force_n: gripper force at which the robot stops (the armhole is caught) [N].
        entry_tilt_rad: largest tilt of the ring plane for the hand to enter it [rad].
        lateral_stiffness_n_per_m: resistance of the draped jacket to the armhole being held off the arm
            axis [N/m] (chosen: a loose jacket drapes, ~30 N/m; the tube default 100 N/m is a glove's).
    """

    armhole_radius_m: float = 0.075
    armhole_band_m: float = 0.10
    hoop_stiffness_n_per_m2: float = 200.0
    axial_stiffness_n_per_m: float = 300.0
    friction_coefficient: float = 0.45
    weight_drag_n: float = 1.0
    armhole_drop_m: float = 0.12
    caught_force_n: float = 15.0
    entry_tilt_rad: float = 1.0
    lateral_stiffness_n_per_m: float = 30.0
    tube: TubeParams = field(init=False)

    def __post_init__(self) -> None:
        check_positive(self.armhole_radius_m, "JacketParams.armhole_radius_m")
        check_in_range(self.friction_coefficient, "JacketParams.friction_coefficient", 0.0, 2.0)
        object.__setattr__(self, "tube", TubeParams(
            rest_radius_m=self.armhole_radius_m, rest_length_m=self.armhole_band_m,
            hoop_stiffness_n_per_m2=self.hoop_stiffness_n_per_m2,
            axial_stiffness_n_per_m=self.axial_stiffness_n_per_m,
            friction_coefficient=self.friction_coefficient,
            lateral_stiffness_n_per_m=self.lateral_stiffness_n_per_m))


def armhole_centre(p_gripper: ArrayLike, params: JacketParams) -> F64:
    """Where the armhole ring hangs for a gripper at ``p_gripper`` (3,) [m]."""
    p = np.asarray(p_gripper, dtype=float)
    out: F64 = p + np.array([0.0, 0.0, -params.armhole_drop_m])
    return out


@dataclass
class ArmholeState:
    """Topology of one armhole on the arm chain (explicit state, changed only by events).

    Attributes:
        segment: index into the arm chain (0 hand, 1 forearm, 2 upper arm) the ring is around, or -1.
        depth_m: insertion depth along that capsule, from its tip [m].
        peak_force_n: largest gripper force so far [N].
        caught: the gripper force passed ``caught_force_n``.
        slid_off: the ring came off over the hand.
        done: the ring reached the shoulder end of the upper arm.
    """

    segment: int = -1
    depth_m: float = 0.0
    peak_force_n: float = 0.0
    caught: bool = False
    slid_off: bool = False
    done: bool = False


def advance_armhole(state: ArmholeState, chain: list[BodyCapsule], p_grip: ArrayLike,
                    params: JacketParams) -> SlideResult | None:
    """One quasi-static update of an armhole held at ``p_grip`` on the arm chain (hand, forearm, upper arm).

    The armhole passes from one capsule to the next when it reaches its base; it is done at the
    upper arm's base (the shoulder).  Returns the slide result (None if the ring is not on the arm).
    """
    if state.segment < 0 or state.done or state.slid_off:
        return None
    while True:
        cap = chain[state.segment]
        res = slide_opening(params.tube, cap, state.depth_m, p_grip, extra_resistance_n=params.weight_drag_n,
                            grasp_offset_m=0.0)
        state.depth_m = res.depth_m
        if res.slid_off:
            if state.segment == 0:
                state.slid_off = True
                state.segment = -1
            else:  # back onto the previous (more distal) capsule
                state.segment -= 1
                state.depth_m = chain[state.segment].length_m
        elif res.depth_m >= cap.length_m - 1e-9:
            if state.segment == len(chain) - 1:
                state.done = True
                res = _over_the_shoulder(res, cap)
            else:
                state.segment += 1
                state.depth_m = 0.0
                # a capsule's base is a joint, not a stop: when the gripper is already past it (its
                # projection lies on the next capsule), the ring carries on in the same update instead of
                # being held at the joint while the gripper pulls on (that held stretch read as a one-update
                # 15-36 N force on the gripper each time the armhole passed the wrist or the elbow)
                if project_on_capsule(p_grip, chain[state.segment]).depth_m > 0.0:
                    continue
        break
    force = vector_norm(res.force_on_gripper_n)
    state.peak_force_n = max(state.peak_force_n, force)
    if force > params.caught_force_n:
        state.caught = True
    return res


def _over_the_shoulder(res: SlideResult, upper_arm: BodyCapsule) -> SlideResult:
    """The update in which the armhole reaches the shoulder (the chain's base) and leaves the arm chain.

    Beyond the shoulder the chain resists nothing (the armhole goes on over the shoulder, which the chain
    does not model), so the gripper feels at most the friction the ring slid against up to there
    (``required_force_n``), not a stretch from the shoulder to wherever the gripper's projection lies
    beyond it; the lateral drape is unchanged. (Without this the done update returned k_a x the
    overshoot, 25-33 N on the quick bench, once, and then nothing: a stop of a dressed arm.)
    """
    a = upper_arm.axis
    f = res.force_on_gripper_n
    along = float(f @ a)  # the axial part: -(axial force) along the axis (slide_opening's sign)
    pull = min(-along, res.required_force_n)
    return res._replace(force_on_gripper_n=f - along * a - pull * a)


class ArmChainSource(Protocol):
    """The body a jacket is put on, as the garment sees it (world frame)."""

    def arm_chain(self, side: str) -> list[BodyCapsule]:
        """Hand, forearm and upper-arm capsules of arm ``side`` (base proximal, tip distal) [m]."""
        ...

    def pose_version(self, side: str) -> int:
        """A counter that changes whenever arm ``side`` moves."""
        ...


class JacketGarment:
    """The sleeveless jacket held at its shoulder areas by two grippers (a ``GarmentCoupling``).

    Each armhole hangs below the gripper that holds that side (:func:`armhole_centre`) while that
    gripper is closed. Rules (the mechanics of :func:`advance_armhole`, unchanged):

    * right armhole: when the user's right arm moves and the hand's centre (mid wrist-fingertip) is
      within the ring's clearance (armhole radius - hand radius) of the ring centre, the hand is in:
      the ring is around the hand at half its length. From then on every world step slides it along
      hand, forearm and upper arm with the right gripper (:func:`advance_armhole`) and returns its
      force on the gripper; off the arm (not entered, slid off, or done at the shoulder) it pulls nothing;
    * left armhole: when the user's left arm moves, the arm is in if the upper arm's armhole point
      (``ARMHOLE_POINT_ON_UPPER_ARM``) is within the armhole radius of the left ring.

    Args:
        params: jacket mechanics.
        body: the user's arms, world frame.
        grippers: armhole side -> arm name of the gripper holding it.
    """

    def __init__(self, params: JacketParams, body: ArmChainSource,
                 grippers: Mapping[str, str] | None = None) -> None:
        self.params = params
        self.body = body
        self.grippers = dict(grippers or {"left": "left", "right": "right"})
        self.right = ArmholeState()
        self.left_on = False
        self.last_force_n = np.zeros(3)
        self._ring: dict[str, F64 | None] = dict.fromkeys(self.grippers)
        self._closed: dict[str, bool] = dict.fromkeys(self.grippers.values(), False)
        self._version = {side: body.pose_version(side) for side in self.grippers}

    # -- GarmentCoupling
    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, GripperState]) -> dict[str, F64]:
        """Read the grippers, apply the user's moves, slide the right armhole; forces (3,) [N] per gripper."""
        for side, arm in self.grippers.items():
            g = grippers.get(arm)
            if g is None:
                continue
            self._closed[arm] = bool(g.closed)
            self._ring[side] = armhole_centre(g.p_world_m, self.params)
        self._sync_body()
        force = np.zeros(3)
        ring = self._ring.get("right")
        if ring is not None and self._closed[self.grippers["right"]]:
            res = advance_armhole(self.right, self.body.arm_chain("right"), ring, self.params)
            if res is not None:
                force = np.asarray(res.force_on_gripper_n, dtype=float)
        self.last_force_n = force
        return {arm: (force.copy() if side == "right" else np.zeros(3)) for side, arm in self.grippers.items()}

    def holds(self, arm: str) -> bool:
        """A closed gripper holds the jacket's shoulder area."""
        return self._closed.get(arm, False)

    # -- state (the garment's truth: success criteria and records, not sensing)
    def ring_centre(self, side: str) -> F64:
        """Centre (3,) [m, world] of armhole ``side`` at the last world step.

        Raises:
            InputError: unknown side, or the garment was never advanced (not registered with a world).
        """
        ring = self._ring.get(side)
        if ring is None:
            raise InputError(f"ring_centre: no armhole {side!r} seen yet (sides: {', '.join(self._ring)}); "
                             "register the garment with robot.sim.add_garment first")
        return ring.copy()

    def armhole_on_arm(self, side: str) -> bool:
        """Whether the user's arm ``side`` is in its armhole (right: around the arm or done)."""
        self._sync_body()
        if side == "right":
            return self.right.segment >= 0 or self.right.done
        return self.left_on

    def _sync_body(self) -> None:
        """Apply the entry rules for every arm of the user that moved since the last call."""
        p = self.params
        for side in self.grippers:
            v = self.body.pose_version(side)
            if v == self._version[side]:
                continue
            self._version[side] = v
            ring = self._ring[side]
            if ring is None or not self._closed[self.grippers[side]]:
                continue
            hand, _, upper = self.body.arm_chain(side)
            if side == "right":
                st = self.right
                if st.segment >= 0 or st.done or st.slid_off:
                    continue
                hand_centre = 0.5 * (hand.base_array + hand.tip_array)
                if vector_norm(hand_centre - ring) <= p.armhole_radius_m - hand.radius_m:
                    st.segment, st.depth_m = 0, 0.5 * hand.length_m
            else:
                a = upper.base_array
                point = a + ARMHOLE_POINT_ON_UPPER_ARM * (upper.tip_array - a)
                self.left_on = vector_norm(point - ring) <= p.armhole_radius_m
