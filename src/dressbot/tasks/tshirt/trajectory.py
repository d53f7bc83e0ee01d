"""The demonstration file: recorded end-effector pose trajectories of both arms (seed 001, §3.2).

Format (CSV, UTF-8), documented in ``docs/tshirt.md``::

    # dressbot-tshirt-demonstration v1
    # frame: robot_base
    # clothing_start_s: 3.000
    # inclination_deg: 0.0
    # landmark left wrist: 0.41 0.18 0.05
    # landmark left shoulder: 0.90 0.18 0.05
    # landmark right wrist: ...
    # landmark right shoulder: ...
    t_s,left_px_m,left_py_m,left_pz_m,left_qw,left_qx,left_qy,left_qz,right_px_m,...,right_qz
    0.000,0.512,...

* ``t_s`` strictly increasing [s]; positions of the gripper tip in the robot base frame [m]; unit
  quaternions ``(w, x, y, z)`` of the gripper orientation (dressbot's order; seed 001 writes
  ``(q_x, q_y, q_z, q_w)``).
* ``clothing_start_s``: where the reaching part (home to fingers) ends and the clothing part (fingers to
  shoulder) begins; the DMPs are learned on the clothing part.
* landmarks: the mannequin's wrist and shoulder points perceived at teaching time (robot frame, [m]);
  generalisation moves the DMP start/goal with the newly perceived points.

:func:`load_demonstration` validates everything and raises :class:`InputError` naming the line and the
problem (monotonic time, unit quaternions, no NaN, at least :data:`MIN_SAMPLES` samples).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.core.io import write_atomic

F64 = NDArray[np.float64]

MAGIC = "dressbot-tshirt-demonstration v1"
ARMS = ("left", "right")
LANDMARKS = ("wrist", "shoulder")
MIN_SAMPLES = 20
QUAT_NORM_TOL = 1e-3
_AXES = ("px_m", "py_m", "pz_m", "qw", "qx", "qy", "qz")
COLUMNS = ("t_s", *(f"{a}_{c}" for a in ARMS for c in _AXES))


@dataclass
class Demonstration:
    """One kinesthetic demonstration of both arms.

    Attributes:
        t_s: (n,) sample times [s].
        p: arm -> (n, 3) gripper-tip positions in the robot base frame [m].
        q: arm -> (n, 4) gripper orientations, unit quaternions (w, x, y, z).
        clothing_start_s: start of the clothing part [s].
        inclination_deg: mannequin arm inclination during the demonstration [deg] (Fig. 4).
        landmarks: arm -> {"wrist": (3,), "shoulder": (3,)} perceived points, robot frame [m].
    """

    t_s: F64
    p: dict[str, F64]
    q: dict[str, F64]
    clothing_start_s: float
    inclination_deg: float = 0.0
    landmarks: dict[str, dict[str, F64]] = field(default_factory=dict)

    def clothing_part(self) -> tuple[F64, dict[str, F64], dict[str, F64]]:
        """Times (from 0), positions and orientations of the clothing part only."""
        m = self.t_s >= self.clothing_start_s - 1e-9
        t = self.t_s[m] - self.t_s[m][0]
        return t, {a: self.p[a][m] for a in ARMS}, {a: self.q[a][m] for a in ARMS}


def _fmt(v: float) -> str:
    return f"{v:.6f}"


def dumps_demonstration(demo: Demonstration) -> str:
    """The file text of ``demo``."""
    out = io.StringIO()
    out.write(f"# {MAGIC}\n# frame: robot_base\n")
    out.write(f"# clothing_start_s: {demo.clothing_start_s:.6f}\n# inclination_deg: {demo.inclination_deg:.6f}\n")
    for arm in ARMS:
        for lm in LANDMARKS:
            x, y, z = demo.landmarks[arm][lm]
            out.write(f"# landmark {arm} {lm}: {x:.6f} {y:.6f} {z:.6f}\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS)
    for i, t in enumerate(demo.t_s):
        row = [_fmt(t)]
        for arm in ARMS:
            row += [_fmt(v) for v in demo.p[arm][i]] + [_fmt(v) for v in demo.q[arm][i]]
        w.writerow(row)
    return out.getvalue()


def write_demonstration(path: str | Path, demo: Demonstration) -> Path:
    """Write ``demo`` to ``path`` (atomically)."""
    return write_atomic(path, dumps_demonstration(demo))


def load_demonstration(path: str | Path) -> Demonstration:
    """Read and validate a demonstration file.

    Raises:
        InputError: missing file, wrong header, bad numbers, NaN, non-increasing time, non-unit
            quaternions, too few samples, missing landmarks or a clothing start outside the recording.
    """
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such demonstration file",
                         hint="record one with: dressbot tshirt teach --out demo.csv") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read the demonstration file ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not a dressbot T-shirt demonstration (not UTF-8 at byte {exc.start})") from None
    return loads_demonstration(text, str(p))


def loads_demonstration(text: str, name: str = "demonstration") -> Demonstration:
    """Parse and validate demonstration text (see :func:`load_demonstration`)."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != f"# {MAGIC}":
        raise InputError(f"{name}:1: not a dressbot T-shirt demonstration (expected the header '# {MAGIC}')")
    meta: dict[str, str] = {}
    body_start = None
    for i, line in enumerate(lines[1:], start=2):
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            if sep:
                meta[key.strip()] = value.strip()
            continue
        body_start = i
        break
    if body_start is None:
        raise InputError(f"{name}: no column header and no samples")
    try:
        clothing_start = float(meta["clothing_start_s"])
        inclination = float(meta.get("inclination_deg", "0"))
    except KeyError:
        raise InputError(f"{name}: missing '# clothing_start_s: <seconds>' header line") from None
    except ValueError as exc:
        raise InputError(f"{name}: bad header value ({exc})") from None
    landmarks: dict[str, dict[str, F64]] = {}
    for arm in ARMS:
        landmarks[arm] = {}
        for lm in LANDMARKS:
            key = f"landmark {arm} {lm}"
            if key not in meta:
                raise InputError(f"{name}: missing '# {key}: x y z' header line")
            try:
                v = np.array([float(s) for s in meta[key].split()])
            except ValueError:
                raise InputError(f"{name}: '{key}' must be three numbers, got {meta[key]!r}") from None
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise InputError(f"{name}: '{key}' must be three finite numbers, got {meta[key]!r}")
            landmarks[arm][lm] = v
    try:
        rows = list(csv.reader(lines[body_start - 1 :]))
    except csv.Error as exc:
        raise InputError(f"{name}: not CSV after line {body_start} ({exc})") from None
    header = tuple(c.strip() for c in rows[0])
    if header != COLUMNS:
        missing = [c for c in COLUMNS if c not in header]
        raise InputError(f"{name}:{body_start}: bad column header; missing {missing or 'none'}, "
                         f"expected: {','.join(COLUMNS)}")
    data = []
    for j, row in enumerate(rows[1:], start=body_start + 1):
        if not row:
            continue
        if len(row) != len(COLUMNS):
            raise InputError(f"{name}:{j}: expected {len(COLUMNS)} values, got {len(row)}")
        try:
            vals = [float(c) for c in row]
        except ValueError:
            raise InputError(f"{name}:{j}: non-numeric value in {row!r}") from None
        if not all(np.isfinite(vals)):
            raise InputError(f"{name}:{j}: NaN or infinite value")
        data.append(vals)
    if len(data) < MIN_SAMPLES:
        raise InputError(f"{name}: only {len(data)} samples; a demonstration needs at least {MIN_SAMPLES}")
    A = np.asarray(data)
    t = A[:, 0]
    bad_t = np.flatnonzero(np.diff(t) <= 0)
    if bad_t.size:
        raise InputError(f"{name}:{body_start + 2 + int(bad_t[0])}: time is not strictly increasing "
                         f"({t[bad_t[0]]} then {t[bad_t[0] + 1]})")
    p: dict[str, F64] = {}
    q: dict[str, F64] = {}
    for k, arm in enumerate(ARMS):
        c0 = 1 + 7 * k
        p[arm] = A[:, c0 : c0 + 3].copy()
        qa = A[:, c0 + 3 : c0 + 7].copy()
        err = np.abs(np.linalg.norm(qa, axis=1) - 1.0)
        bad = np.flatnonzero(err > QUAT_NORM_TOL)
        if bad.size:
            raise InputError(f"{name}:{body_start + 1 + int(bad[0])}: {arm} quaternion is not unit "
                             f"(norm {np.linalg.norm(qa[bad[0]]):.4f}, tolerance {QUAT_NORM_TOL})")
        q[arm] = qa / np.linalg.norm(qa, axis=1, keepdims=True)
    if not t[0] <= clothing_start < t[-1]:
        raise InputError(f"{name}: clothing_start_s {clothing_start} is outside the recording [{t[0]}, {t[-1]})")
    if int(np.sum(t >= clothing_start)) < MIN_SAMPLES:
        raise InputError(f"{name}: the clothing part has fewer than {MIN_SAMPLES} samples")
    return Demonstration(t, p, q, clothing_start, inclination, landmarks)
