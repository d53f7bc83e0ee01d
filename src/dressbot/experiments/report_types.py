"""The contract between each system's experiments and ``dressbot reproduce``.

Each task package provides ``dressbot.tasks.<system>.report.build_section(profile, out_dir, progress)``
returning a :class:`ReportSection`; ``dressbot reproduce`` calls them in turn and renders one HTML page.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

Profile = Literal["tiny", "quick", "full"]


@dataclass
class ComparisonRow:
    """One line of a paper-vs-ours table."""

    quantity: str  # e.g. "Table I, ours: success"
    paper: str  # the paper's number as printed, e.g. "23/30"
    ours: str  # ours, formatted the same way
    ours_value: float | None = None  # the number itself (equals the JSON summary's)
    note: str = ""  # one data-driven sentence on the difference


@dataclass
class ReportSection:
    """One paper's part of the report.

    Attributes:
        key: ``"glove"``, ``"tshirt"``, ``"shoe"`` or ``"jacket"``.
        title: heading, naming the seed paper.
        summary: the JSON summary the system's ``bench --json`` prints (same numbers as the table).
        rows: comparison table rows.
        figures: PNG files (absolute or relative to the report directory) with captions.
        parameters: parameters and seeds used (shown in the report).
        discussion: short data-driven paragraphs (markdown-free plain text).
    """

    key: str
    title: str
    summary: dict[str, Any]
    rows: list[ComparisonRow] = field(default_factory=list)
    figures: list[tuple[Path, str]] = field(default_factory=list)
    parameters: dict[str, Any] = field(default_factory=dict)
    discussion: list[str] = field(default_factory=list)
