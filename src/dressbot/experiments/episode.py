"""Recorded episodes: one compressed file per trial, replayable in ``dressbot view``.

File format ``dressbot.episode`` version 1
-----------------------------------------
An episode is a NumPy ``.npz`` archive written with ``numpy.savez_compressed`` (a zip of ``.npy``
members, deflate-compressed) and read with ``allow_pickle=False``; by convention the name ends in
``.episode.npz``. ``T`` is the number of recorded control steps. Members:

==========================  ===============  =================================================================
member                      dtype, shape     meaning
==========================  ===============  =================================================================
``header``                  uint8 (n,)       UTF-8 JSON: ``format`` (``"dressbot.episode"``), ``version`` (1),
                                             ``meta`` (free JSON: task, seed, robot ...), ``joint_names``,
                                             ``segment_names``, ``segment_kinds`` (``"garment"``/``"body"``),
                                             ``segment_rgba``, ``force_names``, ``camera_names``,
                                             ``labels`` (state/primitive strings), ``events``
                                             (``[time_s, name, detail]``), ``has_mjcf``, ``nq``, ``nmocap``,
                                             ``mujoco_version``; optional ``meta.view``: the camera that frames
                                             the scene (``lookat``, ``distance_m``, ``azimuth_deg``,
                                             ``elevation_deg``: MuJoCo's free-camera conventions)
``mjcf``                    uint8 (m,)       UTF-8 MJCF of the scene (optional: robot, people, props), so the
                                             viewer can rebuild the MuJoCo geoms and pose them from ``qpos``
``mjb``                     uint8 (m,)       the scene as a MuJoCo binary model instead (optional; readable
                                             only by the MuJoCo version in the header's ``mujoco_version``)
``time_s``                  float64 (T,)     simulated time of each step [s]
``qpos``                    float32 (T, nq)  MuJoCo ``data.qpos`` per step (only with ``mjcf``/``mjb``)
``q_rad``                   float32 (T, J)   named joint positions (``joint_names``) [rad or m]
``qd_rad_s``                float32 (T, J)   named joint velocities [rad/s or m/s] (NaN if not given)
``segment_a_m``             float32 (T,S,3)  garment components and body proxies drawn as capsules from
``segment_b_m``             float32 (T,S,3)  point a to point b in the world frame [m] (e.g. a tube's base
``segment_radius_m``        float32 (T, S)   opening to its tip), radius [m]
``force_n``                 float32 (T,F,3)  forces in the world frame [N] (e.g. estimated gripper forces)
``state_idx``               int32 (T,)       index into ``labels`` of the task/FSM state (-1: none)
``primitive_idx``           int32 (T,)       index into ``labels`` of the current primitive (-1: none)
``cam_<k>_step``            int32 (K,)       step index of each stored image of camera ``k`` (its position in
                                             ``camera_names``)
``cam_<k>_jpeg``            uint8 (n,)       the JPEG files of those images, concatenated
``cam_<k>_offsets``         int64 (K+1,)     byte offsets of each JPEG in ``cam_<k>_jpeg``
==========================  ===============  =================================================================

Readers must reject a ``version`` newer than they know; writers add members rather than change them.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError
from dressbot.core.io import dumps_json

FORMAT = "dressbot.episode"
VERSION = 1


@dataclass(frozen=True)
class Segment:
    """A capsule-shaped proxy drawn from ``a`` to ``b``: a garment component or a body part.

    Attributes:
        a: (3,) first end in the world frame [m] (a tube's base opening).
        b: (3,) second end [m] (a tube's tip).
        radius_m: radius [m].
    """

    a: ArrayLike
    b: ArrayLike
    radius_m: float


@dataclass(frozen=True)
class Frame:
    """One recorded step, as the viewer reads it.

    Attributes:
        index: step index in ``[0, T)``.
        time_s: simulated time [s].
        qpos: (nq,) MuJoCo positions, or None.
        q_rad: ``{joint: position}``.
        segments: ``{name: (a (3,), b (3,), radius_m)}``.
        forces_n: ``{name: (3,) force [N]}``.
        state: task/FSM state label ("" if none).
        primitive: current primitive label ("" if none).
        mocap_pos: (M, 3) MuJoCo mocap body positions [m], or None (not recorded).
        mocap_quat: (M, 4) their orientations (w, x, y, z), or None.
        force_at_m: ``{name: (3,) point where the force acts [m]}`` for the forces that have one.
    """

    index: int
    time_s: float
    qpos: NDArray[np.float64] | None
    q_rad: dict[str, float]
    segments: dict[str, tuple[NDArray[np.float64], NDArray[np.float64], float]]
    forces_n: dict[str, NDArray[np.float64]]
    state: str
    primitive: str
    mocap_pos: NDArray[np.float64] | None = None
    mocap_quat: NDArray[np.float64] | None = None
    force_at_m: dict[str, NDArray[np.float64]] = field(default_factory=dict)


class EpisodeRecorder:
    """Collects one episode step by step; :meth:`save` writes the file.

    Any task can call :meth:`record` once per control step. Channels are declared up front so that every
    step has the same shape; a channel not given at a step is stored as NaN (forces, segments) or the
    previous value is *not* assumed.

    Args:
        joint_names: names of the joint states to record (e.g. an arm's 7 joints).
        segments: ``{name: (kind, rgba)}`` of garment components (kind ``"garment"``) and body proxies
            (kind ``"body"``) drawn as capsules; rgba in [0, 1].
        force_names: forces to record (e.g. ``["left", "right"]`` gripper forces).
        camera_names: cameras whose images may be given to :meth:`record`.
        mjcf: MJCF text of the scene (optional); then :meth:`record` needs ``qpos``.
        model: the compiled ``mujoco.MjModel`` instead of ``mjcf`` (e.g. ``world.model`` of a
            ``dressbot.sim.World``), stored as MuJoCo binary (tied to this MuJoCo version).
        meta: free JSON metadata (task, seed, robot, parameters).
        image_every: keep every n-th image given per camera (images dominate the file size).
        jpeg_quality: JPEG quality of stored images, 1-100.
    """

    def __init__(
        self,
        joint_names: Sequence[str] = (),
        segments: Mapping[str, tuple[str, Sequence[float]]] | None = None,
        force_names: Sequence[str] = (),
        camera_names: Sequence[str] = (),
        mjcf: str | None = None,
        meta: Mapping[str, Any] | None = None,
        image_every: int = 1,
        jpeg_quality: int = 85,
        model: Any = None,
    ) -> None:
        self.joint_names = list(joint_names)
        segs = dict(segments or {})
        for name, (kind, rgba) in segs.items():
            if kind not in ("garment", "body"):
                raise InputError(f"segments[{name!r}]: kind {kind!r} is not one of 'garment', 'body'")
            check_array(rgba, f"segments[{name!r}] rgba", shape=(4,))
        self.segment_names = list(segs)
        self.segment_kinds = [segs[n][0] for n in self.segment_names]
        self.segment_rgba = [[float(c) for c in segs[n][1]] for n in self.segment_names]
        self.force_names = list(force_names)
        self.camera_names = list(camera_names)
        if mjcf is not None and model is not None:
            raise InputError("episode: give the scene as mjcf or as model, not both")
        self.mjcf = mjcf
        self._mjb: bytes | None = None
        if model is not None:
            import mujoco

            buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
            mujoco.mj_saveModel(model, None, buf)
            self._mjb = buf.tobytes()
        self.meta = dict(meta or {})
        if image_every < 1:
            raise InputError(f"image_every: expected an integer >= 1, got {image_every}")
        self.image_every = int(image_every)
        self.jpeg_quality = int(jpeg_quality)
        self._nq: int | None = None
        self._time: list[float] = []
        self._qpos: list[NDArray[np.float32]] = []
        self._q: list[NDArray[np.float32]] = []
        self._qd: list[NDArray[np.float32]] = []
        self._seg: list[NDArray[np.float32]] = []  # (S, 7): a, b, r
        self._force: list[NDArray[np.float32]] = []
        self._force_at: list[NDArray[np.float32]] = []
        self._mocap: list[NDArray[np.float32]] = []  # (M, 7): pos, quat
        self._nmocap: int | None = None
        self._state: list[int] = []
        self._prim: list[int] = []
        self._labels: dict[str, int] = {}
        self._events: list[list[Any]] = []
        self._images: dict[int, tuple[list[int], list[bytes]]] = {
            k: ([], []) for k in range(len(camera_names))
        }
        self._image_count = [0] * len(self.camera_names)

    def __len__(self) -> int:
        return len(self._time)

    @property
    def _has_scene(self) -> bool:
        return self.mjcf is not None or self._mjb is not None

    def _label(self, text: str | None) -> int:
        if not text:
            return -1
        return self._labels.setdefault(str(text), len(self._labels))

    def record(
        self,
        time_s: float,
        q_rad: ArrayLike | Mapping[str, float] | None = None,
        qd_rad_s: ArrayLike | Mapping[str, float] | None = None,
        qpos: ArrayLike | None = None,
        segments: Mapping[str, Segment | tuple[ArrayLike, ArrayLike, float]] | None = None,
        forces_n: Mapping[str, ArrayLike] | None = None,
        state: str | None = None,
        primitive: str | None = None,
        images: Mapping[str, NDArray[np.uint8]] | None = None,
        mocap_pos: ArrayLike | None = None,
        mocap_quat: ArrayLike | None = None,
        force_at_m: Mapping[str, ArrayLike] | None = None,
    ) -> None:
        """Record one control step.

        Args:
            time_s: simulated time [s]; must increase.
            q_rad: (J,) joint positions in ``joint_names`` order, or a ``{name: value}`` mapping.
            qd_rad_s: (J,) joint velocities, same forms (NaN when omitted).
            qpos: (nq,) MuJoCo ``data.qpos`` (required when the recorder has ``mjcf``).
            segments: ``{name: Segment | (a (3,), b (3,), radius_m)}`` for declared segments.
            forces_n: ``{name: (3,) force in the world frame [N]}`` for declared forces.
            state: task/FSM state label.
            primitive: current primitive label.
            images: ``{camera: (H, W, 3) uint8 RGB}`` for declared cameras.
            mocap_pos: (M, 3) MuJoCo ``data.mocap_pos`` (with a scene; give it at every step or never).
            mocap_quat: (M, 4) ``data.mocap_quat`` (with ``mocap_pos``).
            force_at_m: ``{name: (3,) point where that force acts [m]}`` for declared forces.
        """
        t = float(time_s)
        if self._time and not t > self._time[-1]:
            raise InputError(f"time_s: must increase, got {t} after {self._time[-1]}")
        mocap = self._mocap_row(mocap_pos, mocap_quat)  # checked first: a bad step records nothing
        self._q.append(self._named(q_rad, "q_rad"))
        self._qd.append(self._named(qd_rad_s, "qd_rad_s"))
        if self._has_scene:
            if qpos is None:
                raise InputError("qpos: required at every step when the episode holds an MJCF scene")
            qp = check_array(qpos, "qpos", shape=(None,)).astype(np.float32)
            if self._nq is None:
                self._nq = qp.shape[0]
            elif qp.shape[0] != self._nq:
                raise InputError(f"qpos: expected length {self._nq} (as at step 0), got {qp.shape[0]}")
            self._qpos.append(qp)
        seg = np.full((len(self.segment_names), 7), np.nan, dtype=np.float32)
        for name, value in (segments or {}).items():
            i = self._index(self.segment_names, name, "segments")
            s = value if isinstance(value, Segment) else Segment(*value)
            seg[i, 0:3] = check_array(s.a, f"segments[{name!r}].a", shape=(3,))
            seg[i, 3:6] = check_array(s.b, f"segments[{name!r}].b", shape=(3,))
            seg[i, 6] = float(s.radius_m)
        self._seg.append(seg)
        force = np.full((len(self.force_names), 3), np.nan, dtype=np.float32)
        for name, f in (forces_n or {}).items():
            force[self._index(self.force_names, name, "forces_n")] = check_array(
                f, f"forces_n[{name!r}]", (3,)
            )
        self._force.append(force)
        at = np.full((len(self.force_names), 3), np.nan, dtype=np.float32)
        for name, p in (force_at_m or {}).items():
            at[self._index(self.force_names, name, "force_at_m")] = check_array(p, f"force_at_m[{name!r}]", (3,))
        self._force_at.append(at)
        if mocap is not None:
            self._mocap.append(mocap)
        self._state.append(self._label(state))
        self._prim.append(self._label(primitive))
        step = len(self._time)
        for cam, img in (images or {}).items():
            k = self._index(self.camera_names, cam, "images")
            if self._image_count[k] % self.image_every == 0:
                self._images[k][0].append(step)
                self._images[k][1].append(_encode_jpeg(img, f"images[{cam!r}]", self.jpeg_quality))
            self._image_count[k] += 1
        self._time.append(t)

    def _mocap_row(self, mocap_pos: ArrayLike | None, mocap_quat: ArrayLike | None) -> NDArray[np.float32] | None:
        if mocap_pos is None or mocap_quat is None:
            if (mocap_pos is None) != (mocap_quat is None):
                raise InputError("mocap_pos, mocap_quat: give both or neither")
            if self._nmocap:
                raise InputError("mocap_pos: given at step 0, so required at every step")
            return None
        mp = check_array(mocap_pos, "mocap_pos", shape=(None, 3))
        mq = check_array(mocap_quat, "mocap_quat", shape=(mp.shape[0], 4))
        if self._nmocap is None and not self._time:
            self._nmocap = mp.shape[0]
        if self._nmocap != mp.shape[0]:
            raise InputError(f"mocap_pos: expected {self._nmocap or 0} mocap bodies at every step (as at step 0), "
                             f"got {mp.shape[0]}")
        return np.hstack([mp, mq]).astype(np.float32)

    def record_mujoco(self, model: Any, data: Any, **channels: Any) -> None:
        """Record a step from a MuJoCo ``(model, data)``: time, ``qpos`` and the named joints.

        Other channels (segments, forces_n, state, primitive, images) pass through to :meth:`record`.
        """
        import mujoco

        q = {}
        for name in self.joint_names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise InputError(f"joint_names: {name!r} is not a joint of the model")
            q[name] = float(data.qpos[model.jnt_qposadr[jid]])
        if self._has_scene and model.nmocap:
            channels.setdefault("mocap_pos", np.array(data.mocap_pos))
            channels.setdefault("mocap_quat", np.array(data.mocap_quat))
        self.record(
            float(data.time), q_rad=q, qpos=np.array(data.qpos) if self._has_scene else None, **channels
        )

    def event(self, time_s: float, name: str, detail: str = "") -> None:
        """Add an event (e.g. ``"safety_stop"``) at ``time_s`` [s]."""
        self._events.append([float(time_s), str(name), str(detail)])

    def _named(self, value: ArrayLike | Mapping[str, float] | None, arg: str) -> NDArray[np.float32]:
        out = np.full(len(self.joint_names), np.nan, dtype=np.float32)
        if value is None:
            return out
        if isinstance(value, Mapping):
            for name, v in value.items():
                out[self._index(self.joint_names, name, arg)] = float(v)
            return out
        return check_array(value, arg, shape=(len(self.joint_names),)).astype(np.float32)

    @staticmethod
    def _index(names: list[str], name: str, arg: str) -> int:
        try:
            return names.index(name)
        except ValueError:
            raise InputError(
                f"{arg}: {name!r} was not declared; declared: {', '.join(names) or 'none'}"
            ) from None

    def save(self, path: str | Path) -> Path:
        """Write the episode (see the module docstring for the format) and return its path."""
        if not self._time:
            raise InputError("episode: nothing recorded (call record() at least once)")
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        T = len(self._time)
        seg = np.stack(self._seg) if self.segment_names else np.zeros((T, 0, 7), np.float32)
        header = {
            "format": FORMAT,
            "version": VERSION,
            "meta": self.meta,
            "joint_names": self.joint_names,
            "segment_names": self.segment_names,
            "segment_kinds": self.segment_kinds,
            "segment_rgba": self.segment_rgba,
            "force_names": self.force_names,
            "camera_names": self.camera_names,
            "labels": list(self._labels),
            "events": self._events,
            "has_mjcf": self.mjcf is not None,
            "nq": self._nq or 0,
            "nmocap": self._nmocap or 0,
            "mujoco_version": _mujoco_version(),
        }
        arrays: dict[str, NDArray[Any]] = {
            "header": np.frombuffer(dumps_json(header, indent=None).encode("utf-8"), dtype=np.uint8),
            "time_s": np.asarray(self._time, dtype=np.float64),
            "q_rad": np.stack(self._q).reshape(T, len(self.joint_names)),
            "qd_rad_s": np.stack(self._qd).reshape(T, len(self.joint_names)),
            "segment_a_m": seg[:, :, 0:3],
            "segment_b_m": seg[:, :, 3:6],
            "segment_radius_m": seg[:, :, 6],
            "force_n": np.stack(self._force).reshape(T, len(self.force_names), 3),
            "force_at_m": np.stack(self._force_at).reshape(T, len(self.force_names), 3),
            "state_idx": np.asarray(self._state, dtype=np.int32),
            "primitive_idx": np.asarray(self._prim, dtype=np.int32),
        }
        if self.mjcf is not None:
            arrays["mjcf"] = np.frombuffer(self.mjcf.encode("utf-8"), dtype=np.uint8)
        if self._mjb is not None:
            arrays["mjb"] = np.frombuffer(self._mjb, dtype=np.uint8)
        if self._has_scene:
            arrays["qpos"] = np.stack(self._qpos)
        if self._nmocap and len(self._mocap) == T:
            mocap = np.stack(self._mocap)
            arrays["mocap_pos"], arrays["mocap_quat"] = mocap[:, :, :3], mocap[:, :, 3:]
        for k, (steps, blobs) in self._images.items():
            arrays[f"cam_{k}_step"] = np.asarray(steps, dtype=np.int32)
            arrays[f"cam_{k}_jpeg"] = np.frombuffer(b"".join(blobs), dtype=np.uint8)
            arrays[f"cam_{k}_offsets"] = np.cumsum([0, *map(len, blobs)], dtype=np.int64)
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.")
        try:  # a temporary file and rename: an interrupted save never leaves a partial episode
            with os.fdopen(fd, "wb") as fh:
                np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # as an ordinary file (mkstemp makes it private)
            os.replace(tmp, p)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return p


def _mujoco_version() -> str:
    try:
        import mujoco
    except ModuleNotFoundError:  # pragma: no cover - mujoco is a core dependency
        return ""
    return str(mujoco.__version__)


def _encode_jpeg(img: NDArray[np.uint8], name: str, quality: int) -> bytes:
    import cv2

    a = np.asarray(img)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3:
        raise InputError(f"{name}: expected an (H, W, 3) uint8 RGB image, got {a.dtype} {a.shape}")
    ok, buf = cv2.imencode(".jpg", a[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise InputError(f"{name}: JPEG encoding failed")
    return bytes(buf)


@dataclass
class Episode:
    """A loaded episode (arrays as stored; see the module docstring).

    Use :meth:`frame` for one step and :meth:`image` for a camera image.
    """

    header: dict[str, Any]
    time_s: NDArray[np.float64]
    q_rad: NDArray[np.float32]
    qd_rad_s: NDArray[np.float32]
    segment_a_m: NDArray[np.float32]
    segment_b_m: NDArray[np.float32]
    segment_radius_m: NDArray[np.float32]
    force_n: NDArray[np.float32]
    state_idx: NDArray[np.int32]
    primitive_idx: NDArray[np.int32]
    mjcf: str | None = None
    qpos: NDArray[np.float32] | None = None
    mjb: bytes | None = None
    force_at_m: NDArray[np.float32] | None = None
    mocap_pos: NDArray[np.float32] | None = None
    mocap_quat: NDArray[np.float32] | None = None
    _images: dict[str, tuple[NDArray[np.int32], NDArray[np.uint8], NDArray[np.int64]]] = field(
        default_factory=dict, repr=False
    )

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    @property
    def meta(self) -> dict[str, Any]:
        return dict(self.header.get("meta", {}))

    @property
    def joint_names(self) -> list[str]:
        return list(self.header["joint_names"])

    @property
    def segment_names(self) -> list[str]:
        return list(self.header["segment_names"])

    @property
    def force_names(self) -> list[str]:
        return list(self.header["force_names"])

    @property
    def camera_names(self) -> list[str]:
        return list(self.header["camera_names"])

    @property
    def events(self) -> list[tuple[float, str, str]]:
        return [(float(t), str(n), str(d)) for t, n, d in self.header["events"]]

    @property
    def view(self) -> dict[str, Any] | None:
        """The recorded framing camera (``meta.view``: lookat, distance_m, azimuth_deg, elevation_deg), or None."""
        v = self.header.get("meta", {}).get("view")
        return dict(v) if isinstance(v, dict) else None

    def load_model(self) -> Any:
        """The scene as a ``mujoco.MjModel`` (from ``mjcf``, else ``mjb``), or None if not recorded.

        Raises:
            InputError: the binary model was written by another MuJoCo version.
        """
        import mujoco

        if self.mjcf is not None:
            return mujoco.MjModel.from_xml_string(self.mjcf)
        if self.mjb is None:
            return None
        import tempfile

        written = self.header.get("mujoco_version", "")
        if written and written != mujoco.__version__:
            raise InputError(
                f"episode: its binary model was written by MuJoCo {written}, this is {mujoco.__version__}",
                hint="record with mjcf=... for a version-independent file",
            )
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "scene.mjb"
            path.write_bytes(self.mjb)
            return mujoco.MjModel.from_binary_path(str(path))

    def label(self, idx: int) -> str:
        """The state/primitive label of an index (``""`` for -1)."""
        return "" if idx < 0 else str(self.header["labels"][idx])

    def frame(self, i: int) -> Frame:
        """Step ``i`` (negative indices count from the end)."""
        n = len(self)
        if not -n <= i < n:
            raise InputError(f"frame: index {i} outside [0, {n})")
        i %= n
        segs = {}
        for k, name in enumerate(self.segment_names):
            r = float(self.segment_radius_m[i, k])
            if np.isfinite(r):
                segs[name] = (
                    self.segment_a_m[i, k].astype(np.float64),
                    self.segment_b_m[i, k].astype(np.float64),
                    r,
                )
        forces = {
            name: self.force_n[i, k].astype(np.float64)
            for k, name in enumerate(self.force_names)
            if np.all(np.isfinite(self.force_n[i, k]))
        }
        at = {}
        if self.force_at_m is not None:
            at = {name: self.force_at_m[i, k].astype(np.float64) for k, name in enumerate(self.force_names)
                  if np.all(np.isfinite(self.force_at_m[i, k]))}
        return Frame(
            index=i,
            time_s=float(self.time_s[i]),
            qpos=None if self.qpos is None else self.qpos[i].astype(np.float64),
            q_rad={n: float(v) for n, v in zip(self.joint_names, self.q_rad[i], strict=True)},
            segments=segs,
            forces_n=forces,
            state=self.label(int(self.state_idx[i])),
            primitive=self.label(int(self.primitive_idx[i])),
            mocap_pos=None if self.mocap_pos is None else self.mocap_pos[i].astype(np.float64),
            mocap_quat=None if self.mocap_quat is None else self.mocap_quat[i].astype(np.float64),
            force_at_m=at,
        )

    def image(self, camera: str, step: int) -> NDArray[np.uint8] | None:
        """The latest stored image of ``camera`` at or before ``step`` as (H, W, 3) uint8 RGB, or None."""
        import cv2

        if camera not in self._images:
            raise InputError(
                f"camera: {camera!r} not in episode; cameras: {', '.join(self._images) or 'none'}"
            )
        steps, blob, offsets = self._images[camera]
        j = int(np.searchsorted(steps, step, side="right")) - 1
        if j < 0:
            return None
        buf = blob[offsets[j] : offsets[j + 1]]
        bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        if bgr is None:
            raise InputError(f"episode: image {j} of camera {camera!r} is corrupt")
        return np.ascontiguousarray(bgr[:, :, ::-1])

    def image_steps(self, camera: str) -> NDArray[np.int32]:
        """Step indices at which ``camera`` has a stored image."""
        return self._images[camera][0]


def _header_list(header: dict[str, Any], key: str, name: str, kind: type = str) -> list[Any]:
    v = header.get(key)
    if not isinstance(v, list) or not all(isinstance(x, kind) and not isinstance(x, bool) for x in v):
        raise InputError(f"episode: {name}: header field {key!r} must be a list of {kind.__name__}, got {v!r:.60}")
    return v


def _member(arrays: dict[str, NDArray[Any]], key: str, name: str, kind: str, shape: tuple[int | None, ...],
            note: str = "") -> NDArray[Any]:
    """Member ``key``: numeric of ``kind`` (``"f"`` float, ``"i"`` integer, ``"u"`` bytes) and ``shape``."""
    if key not in arrays:
        raise InputError(f"episode: {name}: member {key!r} is missing")
    a = arrays[key]
    ok_kind = a.dtype.kind in ("f",) if kind == "f" else (a.dtype.kind in ("i", "u") if kind == "i" else
                                                         a.dtype == np.uint8)
    if not ok_kind or a.ndim != len(shape) or any(n is not None and a.shape[i] != n for i, n in enumerate(shape)):
        want = "x".join("*" if n is None else str(n) for n in shape)
        raise InputError(f"episode: {name}: member {key!r} is {a.dtype} {a.shape}, expected {kind} ({want}){note}")
    return a


def load_episode(path: str | Path) -> Episode:
    """Read and check an episode file (every member's dtype and shape, every header field).

    Raises:
        InputError: not a readable episode, another format, a newer version than this reader, or a member
            or header field of the wrong form (the message names the file and the member/field).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"episode: no such file {p}")
    try:
        z = np.load(p, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ValueError("a single .npy array, not an archive")
        with z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError, RuntimeError, NotImplementedError,
            zlib.error) as exc:
        raise InputError(f"episode: {p} is not a dressbot episode file ({type(exc).__name__}: {exc})"[:300]) from None
    if "header" not in arrays:
        raise InputError(f"episode: {p} has no header member; not a dressbot episode")
    try:
        header = json.loads(np.asarray(arrays["header"]).tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise InputError(f"episode: {p}: corrupt header ({exc})") from None
    if not isinstance(header, dict):
        raise InputError(f"episode: {p}: corrupt header (a JSON {type(header).__name__}, expected an object)")
    if header.get("format") != FORMAT:
        raise InputError(f"episode: {p}: format {header.get('format')!r:.40}, expected {FORMAT!r}")
    version = header.get("version", 0)
    if isinstance(version, bool) or not isinstance(version, int):
        raise InputError(f"episode: {p}: header field 'version' must be an integer, got {version!r:.40}")
    if version > VERSION:
        raise InputError(
            f"episode: {p}: version {version} is newer than this reader (version {VERSION})",
            hint="upgrade dressbot",
        )
    name = str(p)
    joints = _header_list(header, "joint_names", name)
    segments = _header_list(header, "segment_names", name)
    forces = _header_list(header, "force_names", name)
    cameras = _header_list(header, "camera_names", name)
    labels = _header_list(header, "labels", name)
    events = header.get("events", [])
    if not isinstance(events, list) or not all(isinstance(e, list) and len(e) == 3 for e in events):
        raise InputError(f"episode: {name}: header field 'events' must be a list of [time_s, name, detail]")
    if not isinstance(header.get("meta", {}), dict):
        raise InputError(f"episode: {name}: header field 'meta' must be an object")
    t = _member(arrays, "time_s", name, "f", (None,))
    T = t.shape[0]
    if T == 0 or not np.all(np.isfinite(t)):
        raise InputError(f"episode: {name}: member 'time_s' must hold at least one finite time")
    J, S, F = len(joints), len(segments), len(forces)
    steps_note = f"; {T} steps in 'time_s'"
    m = {k: _member(arrays, k, name, kind, shape, steps_note) for k, kind, shape in (
        ("q_rad", "f", (T, J)), ("qd_rad_s", "f", (T, J)), ("segment_a_m", "f", (T, S, 3)),
        ("segment_b_m", "f", (T, S, 3)), ("segment_radius_m", "f", (T, S)), ("force_n", "f", (T, F, 3)),
        ("state_idx", "i", (T,)), ("primitive_idx", "i", (T,)))}
    for k in ("state_idx", "primitive_idx"):
        if T and (int(m[k].min()) < -1 or int(m[k].max()) >= len(labels)):
            raise InputError(f"episode: {name}: member {k!r} indexes outside the {len(labels)} labels")
    qpos = None
    if "qpos" in arrays:
        nq = header.get("nq", 0)
        if isinstance(nq, bool) or not isinstance(nq, int) or nq < 0:
            raise InputError(f"episode: {name}: header field 'nq' must be an integer >= 0, got {nq!r:.40}")
        qpos = _member(arrays, "qpos", name, "f", (T, nq), steps_note)
    force_at = _member(arrays, "force_at_m", name, "f", (T, F, 3), steps_note) if "force_at_m" in arrays else None
    mocap_pos = mocap_quat = None
    if "mocap_pos" in arrays:
        nm = header.get("nmocap", 0)
        if isinstance(nm, bool) or not isinstance(nm, int) or nm < 0:
            raise InputError(f"episode: {name}: header field 'nmocap' must be an integer >= 0, got {nm!r:.40}")
        mocap_pos = _member(arrays, "mocap_pos", name, "f", (T, nm, 3), steps_note)
        mocap_quat = _member(arrays, "mocap_quat", name, "f", (T, nm, 4), steps_note)
    mjcf = None
    if "mjcf" in arrays:
        try:
            mjcf = _member(arrays, "mjcf", name, "u", (None,)).tobytes().decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"episode: {name}: member 'mjcf' is not UTF-8 text") from None
    images = {}
    for ci, cam in enumerate(cameras):
        steps = _member(arrays, f"cam_{ci}_step", name, "i", (None,))
        blob = _member(arrays, f"cam_{ci}_jpeg", name, "u", (None,))
        offsets = _member(arrays, f"cam_{ci}_offsets", name, "i", (steps.shape[0] + 1,))
        if (steps.size and (int(steps.min()) < 0 or int(steps.max()) >= T or np.any(np.diff(steps) < 0))) or \
                int(offsets[0]) != 0 or int(offsets[-1]) != blob.shape[0] or np.any(np.diff(offsets) < 0):
            raise InputError(f"episode: {name}: camera {cam!r} (cam_{ci}_*): steps or JPEG offsets out of range")
        images[cam] = (steps, blob, offsets)
    return Episode(
        header=header,
        time_s=t,
        q_rad=m["q_rad"],
        qd_rad_s=m["qd_rad_s"],
        segment_a_m=m["segment_a_m"],
        segment_b_m=m["segment_b_m"],
        segment_radius_m=m["segment_radius_m"],
        force_n=m["force_n"],
        state_idx=m["state_idx"],
        primitive_idx=m["primitive_idx"],
        mjcf=mjcf,
        qpos=qpos,
        mjb=_member(arrays, "mjb", name, "u", (None,)).tobytes() if "mjb" in arrays else None,
        force_at_m=force_at,
        mocap_pos=mocap_pos,
        mocap_quat=mocap_quat,
        _images=images,
    )


def episode_bytes_summary(path: str | Path) -> dict[str, int]:
    """Compressed size of each member of an episode file [bytes] (to see what dominates)."""
    with zipfile.ZipFile(path) as zf:
        return {i.filename.removesuffix(".npy"): i.compress_size for i in zf.infolist()}


__all__ = [
    "FORMAT",
    "VERSION",
    "Episode",
    "EpisodeRecorder",
    "Frame",
    "Segment",
    "episode_bytes_summary",
    "load_episode",
]
