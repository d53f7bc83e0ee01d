"""Render the ``dressbot reproduce`` report: one self-contained HTML page plus its JSON summary.

The page holds, per paper, the comparison table (paper's number beside ours), the embedded figures,
the parameters and seeds used, the discussion paragraphs and the system's raw JSON summary. A section
that is missing or failed is rendered as a "not available: <reason>" block.

Every comparison table is machine-readable: ``<table class="comparison" data-section="glove">`` whose
``<tr class="row">`` carry the row's number in ``data-value`` (``repr`` of the float, so it parses back
exactly). :func:`read_tables` parses them again; the numbers equal ``rows[i].ours_value`` of the same
section in ``summary.json``.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from typing import Any, Literal

from dressbot.core.io import dumps_json, write_atomic, write_json
from dressbot.experiments.report_types import ReportSection

Status = Literal["ok", "missing", "failed"]

#: The systems in report order, with their seed paper.
SYSTEM_TITLES: dict[str, str] = {
    "glove": "Glove dressing: bi-manual multi-component garment manipulation (seed 000)",
    "tshirt": "T-shirt dressing with dynamic movement primitives (seed 001)",
    "shoe": "I-DRESS personalised shoe-fitting assistant (seed 002)",
    "jacket": "Personalised jacket dressing from user models (seed 003)",
}


@dataclass
class SectionOutcome:
    """What running one system's ``build_section`` gave.

    Attributes:
        key: system key (``"glove"`` ...).
        status: ``"ok"``, ``"missing"`` (no report module in this build) or ``"failed"`` (it raised).
        section: the section when ``status == "ok"``.
        reason: why it is not available (empty when ok).
        elapsed_s: wall-clock time of ``build_section`` [s].
    """

    key: str
    status: Status
    section: ReportSection | None = None
    reason: str = ""
    elapsed_s: float = 0.0


@dataclass(frozen=True)
class ReportMeta:
    """Provenance shown at the top of the report and stored in ``summary.json``."""

    profile: str
    created_utc: str
    dressbot_version: str
    git_commit: str = ""
    backend: str = "local"
    extra: dict[str, Any] = field(default_factory=dict)


def summary_dict(outcomes: Sequence[SectionOutcome], meta: ReportMeta) -> dict[str, Any]:
    """The JSON summary of a report: meta plus, per section, its status, rows and raw summary."""
    sections: dict[str, Any] = {}
    for o in outcomes:
        entry: dict[str, Any] = {"status": o.status, "reason": o.reason, "elapsed_s": round(o.elapsed_s, 3)}
        if o.section is not None:
            s = o.section
            entry.update(
                title=s.title,
                summary=s.summary,
                rows=[asdict(r) for r in s.rows],
                parameters=s.parameters,
                discussion=list(s.discussion),
                figures=[[str(p), cap] for p, cap in s.figures],
            )
        sections[o.key] = entry
    return {"meta": asdict(meta), "sections": sections}


def write_report(
    out_dir: str | Path, outcomes: Sequence[SectionOutcome], meta: ReportMeta
) -> dict[str, Path]:
    """Write ``index.html`` and ``summary.json`` into ``out_dir``.

    The JSON is normalised first (numpy values, paths -> plain JSON) and the HTML is rendered from the
    same normalised numbers, so the two cannot disagree.

    Returns:
        paths: ``{"html": ..., "json": ...}``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = json.loads(dumps_json(summary_dict(outcomes, meta)))
    json_path = write_json(out / "summary.json", summary)
    html_path = write_atomic(out / "index.html", render_html(summary, out))
    return {"html": html_path, "json": json_path}


# ---------------------------------------------------------------------------------------------- HTML

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#1d232a;line-height:1.45}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:2px solid #d0d7de;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;width:100%}th,td{border:1px solid #d0d7de;padding:.35em .6em;
text-align:left;vertical-align:top}th{background:#f3f5f7}td.num{font-variant-numeric:tabular-nums;
white-space:nowrap}.meta{color:#57606a;font-size:.9em}.na{background:#fff4e5;border-left:4px solid #f0a020;
padding:.6em 1em}.failed{background:#ffebe9;border-left-color:#cf222e}.ok{color:#1a7f37}.bad{color:#cf222e}
.missing{color:#9a6700}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #d0d7de}
figcaption{font-size:.9em;color:#57606a}
pre{background:#f6f8fa;padding:.6em;overflow:auto;font-size:.85em}details{margin:.6em 0}
"""


def _esc(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _value_attr(v: float | None) -> str:
    if v is None:
        return ""
    return f' data-value="{_esc(repr(float(v)))}"'


def _numeric_leaves(obj: Any) -> Iterable[float]:
    if isinstance(obj, bool):
        return
    if isinstance(obj, int | float):
        yield float(obj)
    elif isinstance(obj, Mapping):
        for v in obj.values():
            yield from _numeric_leaves(v)
    elif isinstance(obj, list | tuple):
        for v in obj:
            yield from _numeric_leaves(v)


def _in_summary(value: float | None, summary: Any) -> bool:
    if value is None:
        return True
    return any(math.isclose(value, leaf, rel_tol=1e-12, abs_tol=1e-12) for leaf in _numeric_leaves(summary))


def _figure_html(path_text: str, caption: str, out_dir: Path) -> str:
    p = Path(path_text)
    if not p.is_absolute():
        p = out_dir / p
    if not p.exists():
        return f'<p class="na">figure missing: {_esc(path_text)} ({_esc(caption)})</p>'
    mime = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml"}.get(
        p.suffix.lower(), "application/octet-stream"
    )
    data = base64.b64encode(p.read_bytes()).decode("ascii")
    return (
        f'<figure><img alt="{_esc(caption)}" src="data:{mime};base64,{data}">'
        f"<figcaption>{_esc(caption)}</figcaption></figure>"
    )


def _params_html(params: Mapping[str, Any]) -> str:
    if not params:
        return ""
    rows = []
    for k, v in params.items():
        text = v if isinstance(v, str) else json.dumps(v, sort_keys=True)
        rows.append(f"<tr><th>{_esc(k)}</th><td><code>{_esc(text)}</code></td></tr>")
    return '<h3>Parameters and seeds</h3><table class="params">' + "".join(rows) + "</table>"


def _section_html(key: str, entry: Mapping[str, Any], out_dir: Path) -> str:
    title = entry.get("title") or SYSTEM_TITLES.get(key, key)
    parts = [f'<section id="{_esc(key)}"><h2>{_esc(title)}</h2>']
    status = entry["status"]
    if status != "ok":
        cls = "na failed" if status == "failed" else "na"
        parts.append(
            f'<div class="{cls}" data-status="{_esc(status)}"><strong>not available:</strong> '
            f"{_esc(entry.get('reason', ''))}</div></section>"
        )
        return "".join(parts)
    summary = entry.get("summary", {})
    parts.append(f'<p class="meta">built in {entry.get("elapsed_s", 0.0):.1f} s</p>')
    parts.append(
        f'<table class="comparison" data-section="{_esc(key)}"><thead><tr><th>quantity</th><th>paper</th>'
        "<th>ours</th><th>note</th></tr></thead><tbody>"
    )
    for row in entry.get("rows", []):
        v = row.get("ours_value")
        checked = "" if _in_summary(v, summary) else ' data-unchecked="true" title="not found in summary"'
        parts.append(
            f'<tr class="row" data-quantity="{_esc(row["quantity"])}"{_value_attr(v)}{checked}>'
            f'<td>{_esc(row["quantity"])}</td><td class="num">{_esc(row["paper"])}</td>'
            f'<td class="num">{_esc(row["ours"])}</td><td>{_esc(row.get("note", ""))}</td></tr>'
        )
    parts.append("</tbody></table>")
    for para in entry.get("discussion", []):
        parts.append(f"<p>{_esc(para)}</p>")
    for path_text, caption in entry.get("figures", []):
        parts.append(_figure_html(path_text, caption, out_dir))
    parts.append(_params_html(entry.get("parameters", {})))
    parts.append(
        "<details><summary>JSON summary</summary><pre>"
        + _esc(json.dumps(summary, indent=2))
        + "</pre></details>"
    )
    parts.append("</section>")
    return "".join(parts)


def render_html(summary: Mapping[str, Any], out_dir: Path) -> str:
    """The report page of a :func:`summary_dict` (figures are embedded as data URIs)."""
    meta = summary["meta"]
    sections = summary["sections"]
    overview = [
        '<table class="overview"><thead><tr><th>paper</th><th>status</th><th>rows</th><th>time [s]</th></tr>'
        "</thead><tbody>"
    ]
    for key, e in sections.items():
        cls = {"ok": "ok", "missing": "missing"}.get(e["status"], "bad")
        overview.append(
            f'<tr data-section="{_esc(key)}"><td><a href="#{_esc(key)}">{_esc(key)}</a></td>'
            f'<td class="{cls}">{_esc(e["status"])}</td><td class="num">{len(e.get("rows", []))}</td>'
            f'<td class="num">{e.get("elapsed_s", 0.0):.1f}</td></tr>'
        )
    overview.append("</tbody></table>")
    head = (
        f'<p class="meta">profile <strong>{_esc(meta["profile"])}</strong> · '
        f"backend {_esc(meta['backend'])} · "
        f"dressbot {_esc(meta['dressbot_version'])}"
        + (f" · commit <code>{_esc(meta['git_commit'][:12])}</code>" if meta.get("git_commit") else "")
        + f" · {_esc(meta['created_utc'])}</p>"
    )
    body = "".join(_section_html(k, e, out_dir) for k, e in sections.items())
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width,initial-scale=1">'
        f"<title>dressbot reproduce ({_esc(meta['profile'])})</title><style>{_CSS}</style></head><body>"
        "<h1>dressbot: the four papers, reproduced in simulation</h1>"
        f"{head}{''.join(overview)}{body}"
        '<p class="meta">Numbers in the tables equal <code>summary.json</code> beside this page.</p>'
        "</body></html>\n"
    )


# ------------------------------------------------------------------------------------------- parsing


class _TableParser(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[dict[str, Any]]] = {}
        self.status: dict[str, str] = {}
        self._section: str | None = None
        self._row: dict[str, Any] | None = None
        self._cell: list[str] | None = None
        self._current_section_id: str | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "section":
            self._current_section_id = a.get("id")
        elif tag == "div" and "data-status" in a and self._current_section_id:
            self.status[self._current_section_id] = a["data-status"] or ""
        elif tag == "table" and "comparison" in (a.get("class") or "").split():
            self._section = a.get("data-section") or ""
            self.tables[self._section] = []
            self.status[self._section] = "ok"
        elif tag == "tr" and self._section is not None and a.get("class") == "row":
            v = a.get("data-value")
            self._row = {
                "value": float(v) if v is not None else None,
                "cells": [],
                "unchecked": a.get("data-unchecked") == "true",
            }
        elif tag == "td" and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "td" and self._row is not None and self._cell is not None:
            self._row["cells"].append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None and self._section is not None:
            q, paper, ours, note = (self._row["cells"] + [""] * 4)[:4]
            self.tables[self._section].append(
                {
                    "quantity": q,
                    "paper": paper,
                    "ours": ours,
                    "note": note,
                    "ours_value": self._row["value"],
                    "unchecked": self._row["unchecked"],
                }
            )
            self._row = None
        elif tag == "table":
            self._section = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def read_tables(html_text: str) -> tuple[dict[str, list[dict[str, Any]]], dict[str, str]]:
    """Parse a report page back: comparison rows per section, and each section's status.

    Returns:
        tables: ``{key: [{"quantity", "paper", "ours", "note", "ours_value", "unchecked"}, ...]}``.
        status: ``{key: "ok" | "missing" | "failed"}``.
    """
    p = _TableParser()
    p.feed(html_text)
    return p.tables, p.status


def _clip(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"


def format_summary_table(summary: Mapping[str, Any], width: int = 110) -> str:
    """A plain-text table of every section's rows, printed at the end of ``dressbot reproduce``."""
    lines = [f"{'paper / quantity':<50} {'paper':>22} {'ours':>28}", "-" * min(width, 102)]
    for key, e in summary["sections"].items():
        if e["status"] != "ok":
            lines.append(f"{key:<10} NOT AVAILABLE ({e['status']}): {e['reason']}"[:width])
            continue
        lines.append(f"{key:<10} ({e['elapsed_s']:.1f} s)")
        for r in e.get("rows", []):
            lines.append(f"  {_clip(r['quantity'], 48):<48} {_clip(r['paper'], 22):>22} {_clip(r['ours'], 28):>28}")
    return "\n".join(lines)
