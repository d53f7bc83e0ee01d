"""The study's summary: cells 1 / 2 / 2e, completion time over completed trials, distributions over studies."""

from __future__ import annotations

from typing import Any

import pytest

from dressbot.tasks.shoe.participants import make_participants
from dressbot.tasks.shoe.study import effect_values, summarize


def _rec(pid: str, group: int, modality: str, time_s: float, ok: bool, corrections: int,
         calibration: str = "paper", false_accepts: int = 0) -> dict[str, Any]:
    cell = "2e" if group == 2 and calibration == "elevation" else str(group)
    return {"success": ok, "time_s": time_s,
            "metrics": {"participant": pid, "group": group, "modality": modality, "cell": cell,
                        "calibration_mode": calibration, "corrections": corrections, "S_i": 1.0 if ok else 0.5,
                        "rejected": 0, "false_accepts": false_accepts,
                        "fit_outcomes": ["on", "on" if ok else "dropped"], "utterances": 10}}


def _records() -> list[dict[str, Any]]:
    recs = []
    for i, g in enumerate((1, 1, 2, 2)):
        pid = f"P{i + 1:02d}"
        recs.append(_rec(pid, g, "speech", 80.0 + i, True, 0))
        recs.append(_rec(pid, g, "speech", 500.0, False, 0))  # a failed trial: not in the completion time
        recs.append(_rec(pid, g, "pointing", 100.0 + i, True, 2 if g == 1 else 1 + i % 2, false_accepts=1))
        if g == 2:
            recs.append(_rec(pid, g, "pointing", 90.0 + i, True, 0, calibration="elevation"))
    return recs


def test_cells_and_completed_time() -> None:
    s = summarize(_records(), make_participants(0, 4), {})
    g = s["groups"]
    assert g["1"]["speech"]["time_s"] == pytest.approx(80.5)  # (80 + 81) / 2: the 500 s failures left out
    assert g["1"]["speech"]["time_all_s"] == pytest.approx((80 + 81 + 500 + 500) / 4)
    assert g["1"]["speech"]["completed"] == 2 and g["1"]["speech"]["trials"] == 4
    assert g["2e"]["speech"] == g["2"]["speech"]  # 2e's speech trials are group 2's
    assert g["2e"]["pointing"]["corrections"] == 0.0 and g["2e"]["pointing"]["time_s"] == pytest.approx(92.5)
    assert g["2"]["pointing"]["corrections"] == pytest.approx(1.5)
    # paper's comparison on cells 1 and 2 only: per-trial corrections 4/6 (group 1) vs 3/6 (group 2)
    assert s["corrections_reduction"] == pytest.approx((4 / 6 - 3 / 6) / (4 / 6))
    assert s["corrections_reduction_elevation"] == pytest.approx(1.0)
    assert s["trials"] == 12 and s["trials_elevation"] == 2
    assert s["false_accepts_per_trial"] == pytest.approx(4 / 12)
    assert s["false_accept_confirmations"] is None
    assert s["fit_outcomes"] == {"on": 12 + 8, "dropped": 4, "not_on": 0}
    ev = effect_values(s)
    assert ev["corrections_2e_pointing"] == 0.0 and ev["success_rate"] == s["success_rate"]
    assert ev["shoes_dropped_per_trial"] == pytest.approx(4 / 12)  # cells 1 and 2 only (2e's fits are not)
    assert ev["wrong_command_accepts_per_trial"] == 0.0
    assert ev["false_accept_confirmations_per_trial"] is None  # no session asked: not counted, not 0
    s["false_accept_confirmations"] = 3
    assert effect_values(s)["false_accept_confirmations_per_trial"] == pytest.approx(3 / 12)
