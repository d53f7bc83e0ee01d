"""Body regions of the human models and their contact parameters.

Every geom of a person belongs to one body region of ISO/TS 15066:2016 (Annex A, Table A.2), or is a
prop (stand, seat, cradle) that is not part of the person. The region decides which quasi-static contact
force limit the safety monitor applies when the robot touches that geom (``control.safety``); the collision
bits (``dressbot.core.collision``) decide what the geom touches.
"""

from __future__ import annotations

from dataclasses import dataclass

from dressbot.core.errors import InputError


@dataclass(frozen=True)
class ContactParams:
    """MuJoCo contact parameters of a person's geoms.

    Attributes:
        solref: (timeconst [s], dampratio [-]) of the contact's reference acceleration.
        solimp: (d0, dwidth, width [m], midpoint, power) impedance.
        friction: (sliding, torsional, rolling) coefficients [-].
    """

    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.5, 0.95, 0.01, 0.5, 2.0)
    friction: tuple[float, float, float] = (0.5, 0.005, 0.0001)

    def mjcf_attributes(self) -> str:
        """``solref``/``solimp``/``friction`` attributes of a ``<geom>``."""
        return (f'solref="{self.solref[0]:g} {self.solref[1]:g}" '
                f'solimp="{" ".join(f"{v:g}" for v in self.solimp)}" '
                f'friction="{" ".join(f"{v:g}" for v in self.friction)}"')


#: Contact of skin-covered body parts (our choice, see docs/humans.md "Collisions"): softer than MuJoCo's
#: default (solimp d0 0.5 rising to 0.95 over 10 mm of penetration, a tissue-compression scale), critically
#: damped (the tissue does not bounce), Coulomb friction 0.5 (within the 0.2-1.0 range of dry skin on
#: metal and plastics reviewed by Derler & Gerhardt 2012, Tribol. Lett. 45:1-27).
SKIN_CONTACT = ContactParams()
#: Props (stands, seats) are rigid: MuJoCo's default contact.
PROP_CONTACT = ContactParams(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0), friction=(1.0, 0.005, 0.0001))

#: ISO/TS 15066 body regions (Table A.2 names, shortened) used by the human models.
REGIONS = ("skull_forehead", "face", "neck", "back_shoulders", "chest", "abdomen", "pelvis",
           "upper_arm_elbow", "lower_arm_wrist", "hand_finger", "thigh_knee", "lower_leg")

#: Region of each part name (the geom name without the model prefix), or None for a prop. A part that
#: spans several regions takes the one with the lowest force limit: the head capsule holds the face, the
#: trunk box holds chest and abdomen; ISO/TS 15066 lists no feet, so a foot takes the lower leg's limit.
_PART_REGION: dict[str, str | None] = {
    "head": "face", "neck": "neck", "torso": "abdomen", "pelvis": "pelvis",
    "shoulder": "back_shoulders", "upper_arm": "upper_arm_elbow", "forearm": "lower_arm_wrist",
    "wrist": "hand_finger", "hand": "hand_finger", "palm": "hand_finger", "proximal": "hand_finger",
    "middle": "hand_finger", "distal": "hand_finger", "metacarpal": "hand_finger",
    "thigh": "thigh_knee", "shank": "lower_leg", "foot": "lower_leg",
    # props of the models (mannequin stands and arm cradles, the seated user's chair)
    "stand": None, "column": None, "cradle": None, "seat": None, "backrest": None, "post": None,
    "leg0": None, "leg1": None, "leg2": None, "leg3": None,
    "wheel0": None, "wheel1": None, "wheel2": None, "wheel3": None,
}


def region_of_part(part: str) -> str | None:
    """The ISO/TS 15066 region of a geom called ``part`` (its last ``_``-separated words), None for props.

    Raises:
        InputError: the part belongs to no known region (every person geom must have one).
    """
    words = part.split("_")
    for k in range(min(2, len(words)), 0, -1):
        key = "_".join(words[-k:])
        if key in _PART_REGION:
            return _PART_REGION[key]
    raise InputError(f"geom {part!r}: no body region for it (known parts: {', '.join(sorted(_PART_REGION))})")


def is_prop(part: str) -> bool:
    """True for the props of a human model (stands, cradles, the chair)."""
    return region_of_part(part) is None
