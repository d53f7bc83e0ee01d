"""The flex-cloth subset of ``dressbot reproduce --profile full`` (issue 13, item 4).

After a system's section is built at the full profile, :func:`add_flex_subset` runs the system's flex
subset (``dressbot.tasks.<key>.flex_subset.flex_subset``: a subset of its trials again with the garment as
MuJoCo flex cloth, ``--garment flex``, docs/cloth.md) and adds its rows beside the reduced-order results of
the same trials (the same specs and seeds, read back from the section's own trial stream: they are not run
twice) plus a discussion line:

* glove (seed 000): 10 Table I trials per method (seeds 0-9) with the flex glove;
* T-shirt (seed 001): the Fig. 6 sweep at -30..+30 deg in 15-deg steps with the flex sleeves, the full
  profile's trials per angle, on the development and the held-out seeds.

:func:`flex_pairs` and :func:`flex_row` are what those modules build their rows with. Rows give the flex
and the reduced-order success counts of the same trials, their agreement, and the
``diverged`` endings. Only the full profile runs it (the quick and tiny profiles' cost is unchanged).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dressbot.experiments.report_types import ComparisonRow, ReportSection

Record = dict[str, Any]


def flex_pairs(flex: list[Record], reduced: list[Record]) -> list[tuple[Record, Record]]:
    """Flex and reduced-order records of the same trial (experiment, method, seed, params less the garment)."""

    def key(r: dict[str, Any]) -> tuple[Any, ...]:
        p = {k: v for k, v in r.get("params", {}).items() if k not in ("config", "garment")}
        return r["experiment"], r["method"], int(r["seed"]), tuple(sorted((k, str(v)) for k, v in p.items()))

    red = {key(r): r for r in reduced}
    return [(f, red[key(f)]) for f in flex if key(f) in red]


def _diverged(r: dict[str, Any]) -> bool:
    """A trial that ended as ``diverged`` (glove: ``terminated``; T-shirt: an arm's outcome)."""
    m = r.get("metrics", {})
    outcome = m.get("outcome")
    return (m.get("terminated") == "diverged" or bool(m.get("flex", {}).get("diverged"))
            or (isinstance(outcome, dict) and "diverged" in outcome.values()))


def flex_row(label: str, pairs: list[tuple[Record, Record]]) -> ComparisonRow:
    """One report row: the flex successes of the paired trials (the reduced-order's in brackets), their
    success agreement and the flex trials that diverged."""
    n = len(pairs)
    k_flex = sum(bool(f["success"]) for f, _ in pairs)
    k_red = sum(bool(r["success"]) for _, r in pairs)
    agree = sum(bool(f["success"]) == bool(r["success"]) for f, r in pairs)
    div = sum(_diverged(f) for f, _ in pairs)
    return ComparisonRow(f"{label}: success, flex cloth (reduced-order, same trials)", "-",
                         f"{k_flex}/{n} ({k_red}/{n})", k_flex / n if n else None,
                         f"outcome agreement {agree}/{n}; diverged {div}")


#: system key -> the module whose ``flex_subset(section_dir, progress)`` gives its rows (imported lazily, as
#: ``reproduce.SECTION_MODULES``: tasks sit above experiments; tests point these at stand-ins)
SUBSET_MODULES: dict[str, str] = {"glove": "dressbot.tasks.glove.flex_subset",
                                  "tshirt": "dressbot.tasks.tshirt.flex_subset"}
#: system key -> a subset function overriding its module (tests)
SUBSETS: dict[str, Callable[[Path, bool], tuple[list[ComparisonRow], list[str], dict[str, Any]]]] = {}


def add_flex_subset(section: ReportSection, section_dir: Path, progress: bool) -> ReportSection:
    """Run the section's flex subset (if it has one) and add its rows, discussion and summary."""
    fn = SUBSETS.get(section.key)
    if fn is None and section.key in SUBSET_MODULES:
        fn = importlib.import_module(SUBSET_MODULES[section.key]).flex_subset
    if fn is None:
        return section
    rows, notes, summary = fn(Path(section_dir), progress)
    section.rows = [*section.rows, *rows]
    section.discussion = [*section.discussion, *notes]
    section.summary = {**section.summary, "flex_subset": summary}
    return section


__all__ = ["SUBSETS", "SUBSET_MODULES", "add_flex_subset", "flex_pairs", "flex_row"]
