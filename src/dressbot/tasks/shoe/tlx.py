"""Raw NASA-TLX (Hart & Staveland 1988), as used after each experiment in seed 002 (§IV-C).

Six dimensions rated 0-100 (in steps of 5 on the paper form); the raw TLX workload is their unweighted
mean. Simulated people have no workload, so dressbot never produces TLX numbers itself: this module is
for real studies with the assistant (``dressbot shoe tlx``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from dressbot.core.errors import InputError

#: (key, question, low anchor, high anchor)
DIMENSIONS: tuple[tuple[str, str, str, str], ...] = (
    ("mental", "Mental demand: how mentally demanding was the task?", "very low", "very high"),
    ("physical", "Physical demand: how physically demanding was the task?", "very low", "very high"),
    ("temporal", "Temporal demand: how hurried or rushed was the pace of the task?", "very low", "very high"),
    ("performance", "Performance: how successful were you in accomplishing what you were asked to do?",
     "perfect", "failure"),
    ("effort", "Effort: how hard did you have to work to accomplish your level of performance?",
     "very low", "very high"),
    ("frustration", "Frustration: how insecure, discouraged, irritated, stressed and annoyed were you?",
     "very low", "very high"),
)


@dataclass(frozen=True)
class TlxScore:
    """One completed questionnaire.

    Attributes:
        ratings: dimension key -> rating in [0, 100].
        workload: raw TLX, the mean of the six ratings.
    """

    ratings: dict[str, float]
    workload: float


def score(ratings: Sequence[float] | dict[str, float]) -> TlxScore:
    """Validate six ratings (in :data:`DIMENSIONS` order, or by key) and compute the raw TLX.

    Raises:
        InputError: wrong number of ratings, a missing key, or a rating outside [0, 100].
    """
    keys = [d[0] for d in DIMENSIONS]
    if isinstance(ratings, dict):
        missing = [k for k in keys if k not in ratings]
        if missing:
            raise InputError(f"tlx: missing ratings for {', '.join(missing)}")
        values = [float(ratings[k]) for k in keys]
    else:
        values = [float(v) for v in ratings]
        if len(values) != len(keys):
            raise InputError(f"tlx: expected 6 ratings ({', '.join(keys)}), got {len(values)}")
    for k, v in zip(keys, values, strict=True):
        if not 0.0 <= v <= 100.0:
            raise InputError(f"tlx.{k}: expected a rating in [0, 100], got {v}")
    return TlxScore(dict(zip(keys, values, strict=True)), sum(values) / len(values))
