"""The pictures and printout of ``dressbot glove run``: Algorithm 1's ranking, topology, labelled plots."""

from __future__ import annotations

import numpy as np

from dressbot.experiments.filmstrip import ForceTrace
from dressbot.tasks.glove.decision import Primitive, Selection
from dressbot.tasks.glove.report import _topology_rows, contact_sheet, force_plot, primitive_label, ranking
from dressbot.tasks.glove.trial_log import TrialLog


def test_ranking_is_the_selection_reason_sorted_by_misalignment() -> None:
    comps = ((Primitive.BASE_TO_TIP, "thumb", 18.0), (Primitive.BASE_TO_TIP, "middle", 67.0),
             (Primitive.BASE_TO_TIP, "little", 21.0))

    class _C:
        name = "middle"

    sel = Selection(Primitive.BASE_TO_TIP, _C(), comps, 1)  # type: ignore[arg-type]
    assert ranking(sel.reason()) == [("middle", 67.0), ("little", 21.0), ("thumb", 18.0)]
    single = Selection(Primitive.PULLING, _C(), ((Primitive.PULLING, "wrist", float("nan")),), 0)  # type: ignore[arg-type]
    assert ranking(single.reason()) is None


def test_topology_rows_name_misplaced_and_empty_glove_fingers() -> None:
    rows = _topology_rows([[0], [2], [], [3, 4], [4]])
    assert rows[0] == ("thumb", "thumb", "tab:green")
    assert rows[1] == ("index", "middle", "tab:red")  # the middle finger in the index glove finger
    assert rows[2] == ("middle", "empty", "0.5")
    assert rows[3] == ("ring", "ring + little", "tab:red")


def test_labels_and_plots(tmp_path) -> None:
    assert primitive_label("select", "base_to_tip on ring: largest misalignment") == "base_to_tip on ring"
    assert primitive_label("done", "x") is None
    log = TrialLog()
    for k in range(50):
        log.sample(0.02 * k, 1.0 + 0.1 * k, 1.0, float("nan"))
    log.events += [(0.1, "select", "pulling on wrist: only valid action"),
                   (0.5, "select", "angle_alignment on wrist: x")]
    trace = ForceTrace()
    trace.t_s = list(log.t_s)
    trace.true_n = {a: [np.array([0.0, 0.0, f]) for f in log.force_left_n] for a in ("left", "right")}
    trace.estimated_n = {a: [np.array([0.0, 0.0, f + 0.2]) for f in log.force_left_n] for a in ("left", "right")}
    p = force_plot(log, tmp_path / "f.png", trace)
    frame = np.zeros((30, 40, 3), dtype=np.uint8)
    s = contact_sheet([("t=0 s: pulling", frame), ("end", frame)], tmp_path / "c.png",
                      {"contains": [[0], [1], [], [3], []], "fold_deg": 8.3}, [[0], [1], [2], [3], [4]])
    assert p.stat().st_size > 1000 and s.stat().st_size > 1000
