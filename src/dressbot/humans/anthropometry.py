"""Body sizes shared by the mannequin, upper-body and seated-user models.

Segment lengths are fractions of stature ``H`` from Winter, *Biomechanics and Motor Control of Human
Movement* (4th ed., Fig. 4.1, after Drillis & Contini 1966): shoulder height 0.818 H, chin 0.870 H,
hip (greater trochanter) 0.530 H, knee 0.285 H, ankle 0.039 H, upper arm 0.186 H, forearm 0.146 H,
hand 0.108 H, hip width 0.191 H, chest width 0.174 H, foot length 0.152 H, foot breadth 0.055 H.
Two values are not joint-centre distances in Winter's figure and are chosen here (documented in
``docs/humans.md``): the distance between the shoulder (glenohumeral) joint centres, 0.205 H (biacromial
breadth, about 0.234 H in ANSUR II, minus ~2.5 cm per side), and between the hip joint centres, 0.10 H.
Radii are girths / (2 pi) of a 50th-percentile adult male (ANSUR II, rounded) scaled by ``H / 1.755``.

Statures of the presets: ANSUR II (2012) 5th-percentile female 1.52 m, 50th-percentile male 1.755 m,
95th-percentile male 1.87 m (rounded).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from dressbot.core.checks import check_positive
from dressbot.core.errors import InputError

_H_REF = 1.755


@dataclass(frozen=True)
class BodySize:
    """Lengths [m] and radii [m] of one body; defaults are a 50th-percentile adult male (H = 1.755 m).

    Heights are above the floor for a standing person; the seated model uses the segment lengths only.

    Attributes:
        stature_m: standing height H.
        shoulder_width_m: distance between the left and right shoulder joint centres (0.205 H).
        hip_width_m: distance between the hip joint centres (0.10 H).
        trunk_length_m: hip-joint height to shoulder-joint height (0.818 - 0.530) H.
        neck_length_m: shoulder line to chin (0.870 - 0.818) H.
        head_radius_m: radius of the head sphere (0.057 H; its top is at H when standing).
        chest_width_m: chest breadth (0.174 H); chest_depth_m: chest depth (0.13 H).
        upper_arm_length_m, forearm_length_m, hand_length_m: 0.186 H, 0.146 H, 0.108 H.
        thigh_length_m: hip to knee (0.530 - 0.285) H; shank_length_m: knee to ankle (0.285 - 0.039) H.
        ankle_height_m: 0.039 H; foot_length_m: 0.152 H; foot_width_m: 0.055 H.
        upper_arm_radius_m: 0.050 (arm girth ~31 cm); forearm_radius_m: 0.040 (forearm girth ~25 cm
            averaged over its length); hand_thickness_m: 0.030; hand_breadth_m: 0.087.
        thigh_radius_m: 0.075; shank_radius_m: 0.055; neck_radius_m: 0.055; shoulder_radius_m: 0.055.
    """

    stature_m: float = 1.755
    shoulder_width_m: float = 0.205 * 1.755
    hip_width_m: float = 0.10 * 1.755
    trunk_length_m: float = (0.818 - 0.530) * 1.755
    neck_length_m: float = (0.870 - 0.818) * 1.755
    head_radius_m: float = 0.057 * 1.755
    chest_width_m: float = 0.174 * 1.755
    chest_depth_m: float = 0.13 * 1.755
    upper_arm_length_m: float = 0.186 * 1.755
    forearm_length_m: float = 0.146 * 1.755
    hand_length_m: float = 0.108 * 1.755
    thigh_length_m: float = (0.530 - 0.285) * 1.755
    shank_length_m: float = (0.285 - 0.039) * 1.755
    ankle_height_m: float = 0.039 * 1.755
    foot_length_m: float = 0.152 * 1.755
    foot_width_m: float = 0.055 * 1.755
    upper_arm_radius_m: float = 0.050
    forearm_radius_m: float = 0.040
    hand_thickness_m: float = 0.030
    hand_breadth_m: float = 0.087
    thigh_radius_m: float = 0.075
    shank_radius_m: float = 0.055
    neck_radius_m: float = 0.055
    shoulder_radius_m: float = 0.055

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_positive(getattr(self, f.name), f"BodySize.{f.name}")

    @classmethod
    def from_stature(cls, stature_m: float) -> BodySize:
        """Scale the 50th-percentile male geometrically to stature ``stature_m`` [m]."""
        h = check_positive(stature_m, "stature_m")
        k = h / _H_REF
        ref = cls()
        return cls(**{f.name: getattr(ref, f.name) * k for f in dataclasses.fields(cls)})

    @property
    def hip_height_m(self) -> float:
        """Standing hip-joint height above the floor [m] (0.530 H)."""
        return self.thigh_length_m + self.shank_length_m + self.ankle_height_m

    @property
    def shoulder_height_m(self) -> float:
        """Standing shoulder-joint height above the floor [m] (0.818 H)."""
        return self.hip_height_m + self.trunk_length_m

    @property
    def arm_length_m(self) -> float:
        """Shoulder joint to fingertip, straight arm [m]."""
        return self.upper_arm_length_m + self.forearm_length_m + self.hand_length_m


#: Named presets: ANSUR II statures, geometrically scaled.
BODY_SIZES: dict[str, BodySize] = {
    "female_5th": BodySize.from_stature(1.52),
    "male_50th": BodySize(),
    "male_95th": BodySize.from_stature(1.87),
}


def body_size(name_or_size: str | BodySize) -> BodySize:
    """A :class:`BodySize` from a preset name (``female_5th``, ``male_50th``, ``male_95th``) or itself."""
    if isinstance(name_or_size, BodySize):
        return name_or_size
    if name_or_size not in BODY_SIZES:
        raise InputError(f"size: {name_or_size!r} is not one of {', '.join(map(repr, BODY_SIZES))}")
    return BODY_SIZES[name_or_size]
