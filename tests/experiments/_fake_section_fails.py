"""A stand-in system report module whose ``build_section`` raises."""

from __future__ import annotations

from pathlib import Path

from dressbot.experiments.report_types import ReportSection


def build_section(profile: str, out_dir: Path, progress: bool) -> ReportSection:
    raise RuntimeError("simulated failure of a present section")
