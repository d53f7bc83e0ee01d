"""Sleeveless jacket: two armholes, each a short compliant tube sliding along the arm (seed 003, §III-C).

The robot holds the jacket by its two shoulder areas.  Each armhole is a ring hanging
``armhole_drop_m`` below the gripper that holds that side.  The right armhole must first come around
the user's right hand (the user reaches into it; entry by :func:`~dressbot.garments.tube.ring_enters_tip`),
then slides from the hand over the forearm and the upper arm to the shoulder as the right gripper moves
(:func:`~dressbot.garments.tube.slide_opening` on the chain of arm capsules, hand -> forearm -> upper arm).
The left arm is dressed by the user pulling it back into the left armhole.  Friction, the misalignment of
the pull and the fit decide whether the armhole slides, sticks (the gripper force rises past the
"caught" limit) or slides off.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_in_range, check_positive
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.tube import SlideResult, TubeParams, slide_opening

F64 = NDArray[np.float64]

__all__ = ["ArmholeState", "JacketParams", "advance_armhole", "armhole_centre"]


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
    cap = chain[state.segment]
    res = slide_opening(params.tube, cap, state.depth_m, p_grip, extra_resistance_n=params.weight_drag_n,
                        grasp_offset_m=0.0)
    force = float(np.linalg.norm(res.force_on_gripper_n))
    state.peak_force_n = max(state.peak_force_n, force)
    if force > params.caught_force_n:
        state.caught = True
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
        else:
            state.segment += 1
            state.depth_m = 0.0
    return res
