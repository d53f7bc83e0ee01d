"""Scoring of a glove trial on the world's true glove (evaluation only; nothing the robot does reads it)."""

from __future__ import annotations

import numpy as np

from dressbot.garments.glove import N_FINGERS, GloveModel


def success(model: GloveModel, success_tol_m: float) -> tuple[bool, dict[str, float]]:
    """Every skeleton point within ``success_tol_m`` of its target (openings at their bases, the palm's far
    end at the knuckle line), and every glove finger on its own finger (scoring: the true glove)."""
    m = model
    errs = m.alignment_errors_m()
    target_c12 = m.root_point(m.hand.root.length_m - float(m.palm_length_m[2]))
    errs["c_1_2"] = float(np.linalg.norm(m.palm_tip() - target_c12))
    ok = all(v <= success_tol_m for v in errs.values()) and all(
        m.state.contains[i] == (i,) for i in range(N_FINGERS))
    return ok, errs

