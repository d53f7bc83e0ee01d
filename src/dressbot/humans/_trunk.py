"""The trunk (pelvis, torso, neck, head, shoulder parts) shared by the full-body models.

Body frame ``B``: origin at SpineBase (midpoint of the hip joint centres), ``x_B`` forward (the way the
person faces), ``y_B`` to the subject's left, ``z_B`` up along the spine.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from dressbot.humans._common import F64, RGBA, Vec3, lateral_sign
from dressbot.humans._tree import Geom, Link, capsule_geom
from dressbot.humans.anthropometry import BodySize


def trunk_points(size: BodySize) -> dict[str, Vec3]:
    """Named points of the trunk in frame B [m]: spine, neck, head, hips and shoulder joint centres."""
    z_sh = size.trunk_length_m
    z_chin = z_sh + size.neck_length_m
    pts: dict[str, Vec3] = {
        "spine_base": (0.0, 0.0, 0.0),
        "spine_mid": (0.0, 0.0, 0.5 * z_sh),
        "spine_shoulder": (0.0, 0.0, z_sh),
        "neck": (0.0, 0.0, z_sh + 0.6 * size.neck_length_m),
        "head": (0.0, 0.0, z_chin + size.head_radius_m),
    }
    for side in ("left", "right"):
        s = lateral_sign(side)
        pts[f"{side}_hip"] = (0.0, s * size.hip_width_m / 2, 0.0)
        pts[f"{side}_shoulder"] = (0.0, s * size.shoulder_width_m / 2, z_sh)
    return pts


def trunk_geoms(size: BodySize, colours: Mapping[str, RGBA], with_pelvis: bool = True) -> list[Geom]:
    """Pelvis box, torso box, neck capsule, head sphere and the two shoulder capsules (frame B).

    Args:
        size: body size.
        colours: rgba for ``torso``, ``head``, ``left_shoulder``, ``right_shoulder``, ``pelvis``.
        with_pelvis: draw the pelvis block (the seated model draws it with the legs instead).
    """
    z_sh = size.trunk_length_m
    hw = size.chest_width_m / 2
    hd = size.chest_depth_m / 2
    top = z_sh - 0.3 * size.shoulder_radius_m
    geoms = [
        Geom("torso", "box", (hd, hw, top / 2), (0.0, 0.0, top / 2), rgba=colours["torso"]),
        capsule_geom(
            "neck",
            (0, 0, z_sh - size.neck_radius_m),
            (0, 0, z_sh + size.neck_length_m),
            size.neck_radius_m,
            colours["head"],
        ),
        Geom(
            "head",
            "sphere",
            (size.head_radius_m,),
            (0.0, 0.0, z_sh + size.neck_length_m + size.head_radius_m),
            rgba=colours["head"],
        ),
    ]
    if with_pelvis:
        hp = max(size.hip_width_m / 2 + size.thigh_radius_m * 0.8, hw)
        geoms.append(
            Geom(
                "pelvis",
                "box",
                (hd, hp, 0.08 * size.stature_m / 1.755),
                (0.0, 0.0, 0.0),
                rgba=colours["pelvis"],
            )
        )
    for side in ("left", "right"):
        s = lateral_sign(side)
        a = np.array([0.0, s * 0.35 * size.shoulder_width_m / 2, z_sh])
        b = np.array([0.0, s * size.shoulder_width_m / 2, z_sh])
        geoms.append(capsule_geom(f"{side}_shoulder", a, b, size.shoulder_radius_m, colours[f"{side}_shoulder"]))
    return geoms


def trunk_link(
    name: str,
    p_world_base: F64,
    R_world_body: F64,
    size: BodySize,
    colours: Mapping[str, RGBA],
    extra_geoms: tuple[Geom, ...] = (),
    with_pelvis: bool = True,
    parent: str | None = None,
) -> Link:
    """The trunk link (frame B) at ``p_world_base`` / ``R_world_body`` in its parent (world if root)."""
    return Link(
        name,
        parent,
        np.asarray(p_world_base, dtype=float),
        np.asarray(R_world_body, dtype=float),
        geoms=tuple(trunk_geoms(size, colours, with_pelvis)) + extra_geoms,
        sites=trunk_points(size),
    )
