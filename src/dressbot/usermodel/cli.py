"""``dressbot usermodel``: fit a Figueiredo-Jain movement-space model to samples in a CSV file."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from dressbot.core.errors import InputError
from dressbot.core.io import dumps_json
from dressbot.usermodel.fj_gmm import FigueiredoJainGMM
from dressbot.usermodel.regions import component_regions


def read_samples_csv(path: str | Path) -> np.ndarray:
    """Samples from a CSV file: one sample per row, numeric columns, an optional header row.

    Raises:
        InputError: missing/unreadable/empty file, not UTF-8 or not CSV, ragged rows, non-numeric or
            non-finite cells; the message names the file, the line and the column.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file", hint="give a CSV file with one sample per row")
    try:
        text = p.read_bytes().decode("utf-8")
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not a UTF-8 text (CSV) file (byte {exc.start})") from None
    try:
        parsed = list(enumerate(csv.reader(text.splitlines()), start=1))
    except csv.Error as exc:
        raise InputError(f"{p}: not a CSV file ({exc})") from None
    rows = [(n, r) for n, r in parsed if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{p}: the file holds no rows")

    def number(cell: str) -> float | None:
        try:
            return float(cell)
        except ValueError:
            return None

    if any(number(c) is None for c in rows[0][1]):
        rows = rows[1:]  # header row
    if not rows:
        raise InputError(f"{p}: only a header row, no samples")
    ncol = len(rows[0][1])
    data = np.zeros((len(rows), ncol))
    for i, (line, row) in enumerate(rows):
        if len(row) != ncol:
            raise InputError(f"{p}: line {line} has {len(row)} columns, expected {ncol}")
        for j, cell in enumerate(row):
            v = number(cell)
            if v is None:
                raise InputError(f"{p}: line {line}, column {j + 1}: {cell[:40]!r} is not a number")
            if not np.isfinite(v):
                raise InputError(f"{p}: line {line}, column {j + 1}: {cell.strip()!r} is not finite (NaN/inf)")
            data[i, j] = v
    return data


def _fit(args: argparse.Namespace) -> int:
    X = read_samples_csv(args.data)
    gmm = FigueiredoJainGMM(k_min=args.k_min, k_max=args.k_max, tol=args.tol, random_state=args.seed).fit(X)
    out = {
        "n_samples": int(X.shape[0]),
        "n_features": int(X.shape[1]),
        "n_components": gmm.n_components_,
        "weights": gmm.weights_,
        "means": gmm.means_,
        "covariances": gmm.covariances_,
        "regions": [r.value for r in component_regions(gmm.weights_)],
        "mml": gmm.mml_,
        "seed": args.seed,
    }
    if args.json:
        print(dumps_json(out))
    else:
        n, d = X.shape
        print(f"{n} samples of {d} features -> K = {gmm.n_components_} (MML {gmm.mml_:.2f})")
        for k, (w, mu, r) in enumerate(zip(gmm.weights_, gmm.means_, out["regions"], strict=True)):
            print(f"  component {k}: weight {w:.3f}  mean {np.array2string(mu, precision=4)}  {r}")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``usermodel`` sub-commands."""
    sub = parser.add_subparsers(dest="usermodel_command")
    fit = sub.add_parser("fit", help="fit a Figueiredo-Jain GMM to the samples of a CSV file")
    fit.add_argument("data", help="CSV file: one sample per row, numeric columns, optional header row")
    fit.add_argument("--k-min", type=int, default=1, help="smallest number of components (default 1)")
    fit.add_argument("--k-max", type=int, default=10, help="initial number of components (default 10)")
    fit.add_argument("--tol", type=float, default=1e-4, help="relative MML convergence tolerance")
    fit.add_argument("--seed", type=int, default=0, help="random seed of the initialisation")
    fit.add_argument("--json", action="store_true", help="print the fitted model as JSON")
    fit.set_defaults(func=_fit)
