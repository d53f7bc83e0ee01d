"""Pictures of a trial: rendered scene frames at a fixed interval of simulated time, a filmstrip PNG and
an animated image, for every system's ``run`` command (one implementation for all four).

How it works:

* :func:`record_scenes` attaches a :class:`SceneRecorder` to every :class:`~dressbot.sim.World` built
  inside its ``with`` block (:func:`dressbot.sim.world.observe_worlds`); the recorder follows the last
  world built (a T-shirt run without ``--skill`` first teaches in a world of its own). Every
  ``interval_s`` of simulated time it copies the state (``qpos``, mocap poses, the garments' shapes, a
  label) as a sample, and the state at the end of the trial is always a sample. Nothing is rendered
  during the trial (no GL work in the control loop; the trial's own cameras are untouched).
* :meth:`SceneRecorder.render` poses a copy of the world's data at each sample and renders one external
  view (robot, person and garment) and the world's cameras (the simulated RGB(-D) sensors' colour
  images) at a small size.
* Reduced-order garments have no MuJoCo body; they are drawn as capsules in the rendered scene
  (:func:`garment_shapes`: the glove's six tubes in their paint colours, the T-shirt's and the jacket's
  armhole rings where the garment models put them, and the jacket's back between its grippers); flex
  garments as their cloth (the T-shirt's sleeve meshes as lines, the glove's tubes ring to ring). The
  glove's mocap paint proxies, which the task's camera poses only when it takes an image, are hidden in
  these pictures so the glove is drawn once.
* :func:`write_filmstrip` lays out a few evenly spaced samples, each labelled with its simulated time
  and the primitive/state, as one PNG; :func:`write_animation` writes up to 48 of the samples as an
  animated GIF at 0.6 times the size (Pillow; no video encoder to install), played at 4x simulated time.

The pictures show simulator truth (for a reader), never what a task may sense.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError

log = logging.getLogger(__name__)
F64 = NDArray[np.float64]
U8 = NDArray[np.uint8]

#: a garment drawn as a capsule: end points a, b (3,) [m, world], radius [m], RGBA in [0, 1]
Shape = tuple[F64, F64, float, tuple[float, float, float, float]]
#: sides of a polygon drawn for an armhole ring
RING_SIDES = 16
#: tube radius of a drawn armhole ring [m]
RING_TUBE_M = 0.008
#: radius of the line drawn between two held armholes (the garment's back between the grippers) [m]
BACK_RADIUS_M = 0.012
TSHIRT_RGBA = (0.15, 0.55, 0.85, 1.0)
#: radius of a drawn edge of a flex garment's cloth mesh [m]
CLOTH_EDGE_M = 0.003
#: colour of a flex glove's cloth tubes
FLEX_GLOVE_RGBA = (0.9, 0.85, 0.3, 1.0)
JACKET_RGBA = (0.85, 0.35, 0.15, 1.0)


@dataclass(frozen=True)
class ExternalView:
    """A free orbit camera looking at the scene (MuJoCo's ``MjvCamera`` conventions).

    Attributes:
        lookat: (3,) point looked at [m, world].
        distance_m: distance from it [m].
        azimuth_deg: azimuth [deg] (0: looking along +x ... MuJoCo convention).
        elevation_deg: elevation [deg] (negative: from above).
    """

    lookat: tuple[float, float, float]
    distance_m: float = 2.0
    azimuth_deg: float = 150.0
    elevation_deg: float = -25.0


@dataclass(frozen=True)
class FilmstripConfig:
    """What a :class:`SceneRecorder` keeps and renders.

    Attributes:
        view: the external view.
        interval_s: simulated time between samples [s].
        height_px: height of every rendered image [px] (cameras keep their aspect ratio).
        external_width_px: width of the external view [px].
        cameras: world cameras to render beside it (None: all of the world's cameras).
        max_samples: samples kept at most (the interval doubles, dropping every other sample, when a long
            trial would exceed it).
        columns: frames per row of the filmstrip.
        episode_interval_s: simulated time between the steps of the episode file [s] (the state is
            copied this often; the file's steps are resampled onto an even grid of this spacing).
        episode_image_px: height of the camera images stored in the episode file [px] (downscaled from
            the rendered ones; images dominate the file size).
        max_episode_steps: steps kept at most in the episode trace (the spacing doubles beyond).
    """

    view: ExternalView
    interval_s: float = 0.5
    height_px: int = 240
    external_width_px: int = 320
    cameras: tuple[str, ...] | None = None
    max_samples: int = 120
    columns: int = 2
    episode_interval_s: float = 0.1
    episode_image_px: int = 96
    max_episode_steps: int = 3000

    def __post_init__(self) -> None:
        if not self.interval_s > 0:
            raise InputError(f"FilmstripConfig.interval_s: expected > 0 s, got {self.interval_s!r}")
        if self.height_px < 16 or self.external_width_px < 16:
            raise InputError("FilmstripConfig: images must be at least 16 px high and wide")
        if not self.episode_interval_s > 0 or self.max_episode_steps < 2:
            raise InputError("FilmstripConfig: episode_interval_s must be > 0 s and max_episode_steps >= 2")
        if self.max_samples < 2:
            raise InputError(f"FilmstripConfig.max_samples: expected >= 2, got {self.max_samples!r}")


@dataclass
class _Sample:
    time_s: float
    qpos: F64
    mocap_pos: F64
    mocap_quat: F64
    shapes: list[Shape]
    label: str
    #: the true external force on each arm's grasp point (3,) [N, world] and that point (3,) [m, world]
    forces_n: dict[str, F64] = field(default_factory=dict)
    force_at_m: dict[str, F64] = field(default_factory=dict)


@dataclass(frozen=True)
class SceneFrame:
    """One rendered sample: simulated time [s], label, and the images ``{view name: (H, W, 3) uint8}``
    (``"external"`` first, then the world's cameras)."""

    time_s: float
    label: str
    images: dict[str, U8]


# -- garments as drawn shapes ------------------------------------------------------------------------------
def _ring(centre: F64, normal: F64, radius_m: float, rgba: tuple[float, float, float, float]) -> list[Shape]:
    n = normal / max(float(np.linalg.norm(normal)), 1e-12)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    ang = np.linspace(0.0, 2.0 * np.pi, RING_SIDES + 1)
    pts = [centre + radius_m * (np.cos(t) * u + np.sin(t) * v) for t in ang]
    return [(pts[k], pts[k + 1], RING_TUBE_M, rgba) for k in range(RING_SIDES)]


def _glove_shapes(garment: Any) -> list[Shape]:
    from dressbot.garments.glove import FINGER_NAMES
    from dressbot.perception.glove_features import PAINT_RGB

    m = garment.model
    sk = m.skeleton()
    radii = [m.cuff.rest_radius_m] + [t.rest_radius_m for t in m.finger_tubes]
    out: list[Shape] = []
    for k, name in enumerate(("wrist", *FINGER_NAMES)):
        r, g, b = (c / 255.0 for c in PAINT_RGB[name])
        out.append((np.asarray(sk[f"c_{k + 1}_1"], float), np.asarray(sk[f"c_{k + 1}_2"], float), float(radii[k]),
                    (r, g, b, 1.0)))
    return out


def _tshirt_shapes(garment: Any, world: Any) -> list[Shape]:
    from dressbot.garments.tshirt import ring_frame

    out: list[Shape] = []
    for arm, model in garment.armholes.items():
        if model.state.state == "dropped" or arm not in world.arms:
            continue
        pose = world.arms[arm].tip_pose()
        c, n = ring_frame(pose.p, pose.R[:, 2], model.params.hang_m)
        out += _ring(c, n, model.params.armhole_radius_m, TSHIRT_RGBA)
    return out


def _back(points: list[F64], rgba: tuple[float, float, float, float]) -> list[Shape]:
    """The garment's back between two held points (one capsule), or nothing."""
    if len(points) != 2:
        return []
    return [(np.asarray(points[0], dtype=float), np.asarray(points[1], dtype=float), BACK_RADIUS_M, rgba)]


def _jacket_shapes(garment: Any) -> list[Shape]:
    out: list[Shape] = []
    tops: list[F64] = []
    for side in garment.grippers:
        try:
            c = garment.ring_centre(side)
        except InputError:
            continue  # not advanced yet
        normal = np.array([0.0, 1.0, 0.0])
        seg = garment.right.segment if side == "right" else (2 if garment.left_on else -1)
        if seg >= 0:  # around the arm: the ring's plane is across that arm segment
            cap = garment.body.arm_chain(side)[seg]
            normal = cap.tip_array - cap.base_array
        out += _ring(c, normal, garment.params.armhole_radius_m, JACKET_RGBA)
        if garment.holds(garment.grippers[side]):
            tops.append(c + np.array([0.0, 0.0, garment.params.armhole_radius_m]))
    return out + _back(tops, JACKET_RGBA)


def _flex_shapes(garment: Any) -> list[Shape]:
    """A flex garment's cloth: the T-shirt's sleeves as their mesh's rings and lines along them, the glove's
    tubes ring to ring (``cloth_segments``)."""
    from dressbot.garments.flex.shirt import FlexTShirtCoupling

    if isinstance(garment, FlexTShirtCoupling):
        return [(a.copy(), b.copy(), CLOTH_EDGE_M, TSHIRT_RGBA) for a, b in garment.cloth_lines()]
    return [(a, b, r, FLEX_GLOVE_RGBA) for a, b, r in garment.cloth_segments().values()]


def garment_shapes(world: Any) -> list[Shape]:
    """The world's registered garments as capsules to draw (simulator truth, for pictures only)."""
    from dressbot.garments.flex.glove import FlexGloveCoupling
    from dressbot.garments.flex.shirt import FlexTShirtCoupling
    from dressbot.garments.glove_coupling import GloveCoupling
    from dressbot.garments.jacket import JacketGarment
    from dressbot.garments.tshirt import TShirtGarment

    out: list[Shape] = []
    for g in world.garments:
        if isinstance(g, GloveCoupling):
            out += _glove_shapes(g)
        elif isinstance(g, TShirtGarment):
            out += _tshirt_shapes(g, world)
        elif isinstance(g, JacketGarment):
            out += _jacket_shapes(g)
        elif isinstance(g, FlexGloveCoupling | FlexTShirtCoupling):
            out += _flex_shapes(g)
    return out


# -- recording ----------------------------------------------------------------------------------------------
@dataclass
class ForceTrace:
    """The force at each arm's grasp point after every world step: the true external force (3,) [N] and
    the wrench estimate's force (3,) [N] as the task last read it (world frame).

    The estimate is not read by the recorder (reading it would draw sensor samples at other instants than
    the task does): the recorder copies the estimator's last output at the next step, so each row is the
    estimate the controller saw after that step, and the true force at the same instant.
    """

    t_s: list[float] = field(default_factory=list)
    true_n: dict[str, list[F64]] = field(default_factory=dict)
    estimated_n: dict[str, list[F64]] = field(default_factory=dict)
    _pending_true: dict[str, F64] = field(default_factory=dict)

    def add(self, t_s: float, arms: Mapping[str, Any]) -> None:
        self.t_s.append(t_s)
        for name, arm in arms.items():
            self.true_n.setdefault(name, []).append(self._pending_true.get(name, arm.external_force))
            self.estimated_n.setdefault(name, []).append(np.asarray(arm.estimator.wrench[:3], dtype=float).copy())

    def hold_true(self, arms: Mapping[str, Any]) -> None:
        self._pending_true = {name: arm.external_force for name, arm in arms.items()}

    def magnitudes(self, arm: str) -> tuple[F64, F64]:
        """|F_true| and |F_estimated| (T,) [N] of ``arm``."""
        return (np.linalg.norm(np.asarray(self.true_n.get(arm, np.zeros((0, 3)))).reshape(-1, 3), axis=1),
                np.linalg.norm(np.asarray(self.estimated_n.get(arm, np.zeros((0, 3)))).reshape(-1, 3), axis=1))


class SceneRecorder:
    """Keeps a world's state every ``config.interval_s`` of simulated time (see the module docstring).

    Args:
        config: views, interval, sizes.
        label: called at every sample for its label (e.g. the task's current state); None: no label
            (:meth:`relabel` can name samples from the trial's events afterwards).
        clock: the time a sample is shown with [s] (e.g. a session clock that also counts speech and the
            user's own moves); None: the world's simulated time. Samples are still taken every
            ``interval_s`` of the world's time, and whenever :meth:`capture` is called.
    """

    def __init__(self, config: FilmstripConfig, label: Callable[[], str] | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        self.config = config
        self._label = label
        self._clock = clock
        self.world: Any = None
        self.samples: list[_Sample] = []
        self._stepped = False
        self._next_s = 0.0
        self._interval_s = config.interval_s
        self.forces = ForceTrace()
        self._prev_t: float | None = None
        #: the state every ``config.episode_interval_s`` (for the episode file; nothing rendered)
        self.trace: list[_Sample] = []
        self._next_trace_s = 0.0
        self._trace_interval_s = config.episode_interval_s

    def attach(self, world: Any) -> None:
        """Follow ``world`` from now on (samples of a previously followed world are dropped)."""
        self.world = world
        self.samples = []
        self._stepped = False
        self._interval_s = self.config.interval_s
        self._next_s = world.time_s
        self.forces = ForceTrace()
        self._prev_t = None
        self.trace = []
        self._next_trace_s = world.time_s
        self._trace_interval_s = self.config.episode_interval_s
        world.add_step_callback(self._on_step)

    def _on_step(self, world: Any) -> None:
        if world is not self.world:
            return
        if self._prev_t is not None:
            self.forces.add(self._prev_t, world.arms)
        self._prev_t = world.time_s
        self.forces.hold_true(world.arms)
        self._stepped = True
        now = world.time_s + 1e-9
        if now < self._next_s and now < self._next_trace_s:
            return  # the state is copied only when it becomes a sample
        st = self._state(world)
        if now >= self._next_s:
            self._keep(st)
            self._next_s = world.time_s + self._interval_s
        if now >= self._next_trace_s:
            self._keep_trace(st)
            self._next_trace_s = world.time_s + self._trace_interval_s

    def _state(self, world: Any) -> _Sample:
        d = world.data
        forces, at = {}, {}
        for name, arm in world.arms.items():
            forces[name] = np.array(arm.external_force, dtype=float)
            at[name] = np.array(arm.tip_pose().p, dtype=float)
        return _Sample(world.time_s if self._clock is None else float(self._clock()), d.qpos.copy(),
                       d.mocap_pos.copy(), d.mocap_quat.copy(), garment_shapes(world),
                       self._label() if self._label is not None else "", forces, at)

    def _keep_trace(self, s: _Sample) -> None:
        self.trace.append(s)
        if len(self.trace) >= self.config.max_episode_steps:
            self.trace = self.trace[::2]
            self._trace_interval_s *= 2.0

    def _keep(self, s: _Sample) -> None:
        self.samples.append(s)
        if len(self.samples) >= self.config.max_samples:
            self.samples = self.samples[::2]
            self._interval_s *= 2.0

    def capture(self) -> None:
        """Take a sample now (e.g. after a person moved kinematically, which steps no world)."""
        if self.world is not None:
            st = self._state(self.world)
            self._keep(st)
            self._keep_trace(st)

    def finish(self) -> None:
        """Make the world's state now a sample (the trial's ending: after the last step, a person may
        have moved kinematically); it replaces a sample of the same instant."""
        if self.world is None or not self._stepped:
            return  # never stepped: nothing happened in this world
        s = self._state(self.world)
        if not s.label and self.samples:  # no live label: the last one still holds
            s.label = self.samples[-1].label
        for kept in (self.samples, self.trace):
            if kept and abs(kept[-1].time_s - s.time_s) < 1e-9:
                kept[-1] = s
            else:
                kept.append(s)

    def relabel(self, label_at: Callable[[float], str]) -> None:
        """Set each sample's label to ``label_at(time_s)`` (e.g. from the trial's event list)."""
        for s in (*self.samples, *self.trace):
            s.label = label_at(s.time_s)

    def render(self, indices: Sequence[int] | None = None) -> list[SceneFrame]:
        """Render the samples (all, or those at ``indices``)."""
        import mujoco

        from dressbot.sim.proxies import model_with_proxies_hidden
        from dressbot.sim.render import make_camera_renderer

        if self.world is None:
            return []
        world, cfg = self.world, self.config
        model = model_with_proxies_hidden(world)
        data = mujoco.MjData(model)
        h = cfg.height_px
        cams = list(world.cameras) if cfg.cameras is None else list(cfg.cameras)
        for c in cams:
            if c not in world.cameras:
                raise InputError(f"filmstrip camera {c!r}: not a camera of this world ({', '.join(world.cameras)})")
        sizes = {"external": (h, cfg.external_width_px)}
        for c in cams:
            spec = world.cameras[c].spec
            sizes[c] = (h, max(16, int(round(h * spec.width / spec.height))))
        renderers = {k: make_camera_renderer(model, hh, ww) for k, (hh, ww) in sizes.items()}
        free = mujoco.MjvCamera()
        v = cfg.view
        free.lookat[:] = np.asarray(v.lookat, dtype=float)
        free.distance, free.azimuth, free.elevation = v.distance_m, v.azimuth_deg, v.elevation_deg
        cam_ids = {c: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, c) for c in cams}
        chosen = range(len(self.samples)) if indices is None else indices
        frames: list[SceneFrame] = []
        try:
            for i in chosen:
                s = self.samples[i]
                data.qpos[:] = s.qpos
                data.mocap_pos[:] = s.mocap_pos
                data.mocap_quat[:] = s.mocap_quat
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                images: dict[str, U8] = {}
                for name, r in renderers.items():
                    r.update_scene(data, free if name == "external" else cam_ids[name])
                    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                    _add_shapes(r.scene, s.shapes)
                    images[name] = r.render_rgb()
                frames.append(SceneFrame(s.time_s, s.label, images))
        finally:
            for r in renderers.values():
                r.close()
        return frames


def _add_shapes(scene: Any, shapes: Sequence[Shape]) -> None:
    import mujoco

    for a, b, radius, rgba in shapes:
        if scene.ngeom >= scene.maxgeom:
            log.warning("filmstrip: scene full, %d garment shapes not drawn", len(shapes))
            return
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                            np.asarray(rgba, dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, float(radius), np.asarray(a, dtype=float),
                             np.asarray(b, dtype=float))
        scene.ngeom += 1


@contextmanager
def record_scenes(config: FilmstripConfig, label: Callable[[], str] | None = None,
                  clock: Callable[[], float] | None = None) -> Iterator[SceneRecorder]:
    """A :class:`SceneRecorder` following the last world built inside the ``with`` block; finished on exit."""
    from dressbot.sim.world import observe_worlds

    rec = SceneRecorder(config, label, clock)
    with observe_worlds(rec.attach):
        try:
            yield rec
        finally:
            rec.finish()


def label_from_events(events: Sequence[tuple[float, str, str]],
                      state_of: Callable[[str, str], str | None]) -> Callable[[float], str]:
    """A ``label_at(time_s)`` for :meth:`SceneRecorder.relabel`: the state named by the last event at or
    before ``time_s``. ``state_of(name, detail)`` returns the state an event starts (None: no change)."""
    marks = [(float(t), st) for t, n, d in events if (st := state_of(n, d)) is not None]
    marks.sort(key=lambda m: m[0])

    def label_at(time_s: float) -> str:
        cur = ""
        for t, st in marks:
            if t <= time_s + 1e-9:
                cur = st
            else:
                break
        return cur

    return label_at


# -- output --------------------------------------------------------------------------------------------------
def _font(size_px: int) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size_px)
    except TypeError:  # Pillow < 10.1: one bitmap size
        return ImageFont.load_default()


def compose(frame: SceneFrame, band_px: int = 18) -> U8:
    """One frame as one image: the views side by side under a band with ``t = ... s | label``."""
    from PIL import Image, ImageDraw

    imgs = list(frame.images.values())
    h = max(i.shape[0] for i in imgs)
    w = sum(i.shape[1] for i in imgs) + 2 * (len(imgs) - 1)
    canvas = Image.new("RGB", (w, h + band_px), (255, 255, 255))
    x = 0
    draw = ImageDraw.Draw(canvas)
    font = _font(max(9, band_px - 6))
    small = _font(max(8, band_px - 8))
    for name, img in frame.images.items():
        canvas.paste(Image.fromarray(img), (x, band_px))
        draw.text((x + 3, band_px + 2), name, fill=(255, 255, 255), font=small, stroke_width=1,
                  stroke_fill=(0, 0, 0))
        x += img.shape[1] + 2
    text = f"t = {frame.time_s:6.2f} s" + (f"  |  {frame.label}" if frame.label else "")
    size = max(9, band_px - 6)
    while size > 8 and draw.textlength(text, font=font) > w - 8:  # a long label: a smaller font
        size -= 1
        font = _font(size)
    while len(text) > 10 and draw.textlength(text, font=font) > w - 8:  # still too long: cut it
        text = text[:-2].rstrip() + "…"
    draw.text((4, 2), text, fill=(0, 0, 0), font=font)
    return np.asarray(canvas, dtype=np.uint8)


def palette_png(path: str | Path) -> Path:
    """Rewrite a PNG (e.g. a matplotlib figure of rendered frames) with a 256-colour palette (smaller)."""
    from PIL import Image

    with Image.open(path) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    small.save(path, optimize=True)
    return Path(path)


def evenly_spaced(n_samples: int, n: int) -> list[int]:
    """``n`` indices spread evenly over ``n_samples`` samples, the first and the last included."""
    if n_samples <= 0:
        return []
    if n_samples <= n:
        return list(range(n_samples))
    return sorted({int(round(k)) for k in np.linspace(0, n_samples - 1, n)})


def write_filmstrip(frames: Sequence[SceneFrame], path: str | Path, title: str = "", columns: int = 2) -> Path:
    """The frames (composed) as one PNG, in reading order on a grid of ``columns``, under a title line."""
    from PIL import Image, ImageDraw

    if not frames:
        raise InputError(f"{path}: no frames to write (was a world stepped inside record_scenes?)")
    tiles = [compose(f) for f in frames]
    tw, th = max(t.shape[1] for t in tiles), max(t.shape[0] for t in tiles)
    cols = max(1, min(columns, len(tiles)))
    n_rows = (len(tiles) + cols - 1) // cols
    gap, top = 4, (22 if title else 0)
    canvas = Image.new("RGB", (cols * tw + (cols - 1) * gap, top + n_rows * (th + gap)), (255, 255, 255))
    if title:
        ImageDraw.Draw(canvas).text((4, 3), title, fill=(0, 0, 0), font=_font(14))
    for k, t in enumerate(tiles):
        r, c = divmod(k, cols)
        canvas.paste(Image.fromarray(t), (c * (tw + gap), top + r * (th + gap)))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    canvas.save(out)
    # a 256-colour palette: renders are flat-shaded, so this keeps the file small (docs pictures < 200 kB)
    return palette_png(out)


def write_animation(frames: Sequence[SceneFrame], path: str | Path, sim_seconds_per_s: float = 4.0,
                    max_frames: int = 48, scale: float = 0.6) -> Path:
    """The frames as an animated GIF (at most ``max_frames``, evenly spaced, the last included; each
    ``scale`` times its composed size), played ``sim_seconds_per_s`` simulated seconds per second (each
    frame shown for its share of simulated time, at least 50 ms), the last frame held 1.5 s."""
    from PIL import Image

    if not frames:
        raise InputError(f"{path}: no frames to write")
    if not 0.0 < scale <= 1.0:
        raise InputError(f"scale: expected 0 < scale <= 1, got {scale!r}")
    frames = [frames[i] for i in evenly_spaced(len(frames), max(2, max_frames))]
    imgs = [Image.fromarray(compose(f)) for f in frames]
    if scale < 1.0:
        imgs = [im.resize((max(1, round(im.width * scale)), max(1, round(im.height * scale))),
                          Image.Resampling.LANCZOS) for im in imgs]
    times = [f.time_s for f in frames]
    durations = [max(50, int(round(1000.0 * (b - a) / sim_seconds_per_s)))
                 for a, b in zip(times[:-1], times[1:], strict=True)]
    durations.append(1500)
    # one shared palette keeps the file small and the colours steady between frames
    pal = imgs[len(imgs) // 2].quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    q = [im.quantize(palette=pal, dither=Image.Dither.NONE) for im in imgs]
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    q[0].save(out, save_all=True, append_images=q[1:], duration=durations, loop=0, optimize=True)
    return out


def even_grid(times_s: Sequence[float], interval_s: float) -> tuple[F64, NDArray[np.int64]]:
    """An even time grid over ``times_s`` (increasing) and, for each grid time, the index of the last
    time at or before it (the state then still holds): ``(grid (n,) [s], index (n,))``. The grid starts
    at the first time, steps ``interval_s`` and ends at the first grid time at or after the last time."""
    t = np.asarray(times_s, dtype=float)
    n = int(np.ceil((t[-1] - t[0]) / interval_s - 1e-9)) + 1
    grid = t[0] + interval_s * np.arange(n)
    idx = np.searchsorted(t, grid + 1e-9, side="right") - 1
    return grid, np.clip(idx, 0, len(t) - 1)


def _downscale(img: U8, height_px: int) -> U8:
    import cv2

    if img.shape[0] <= height_px:
        return img
    w = max(1, int(round(img.shape[1] * height_px / img.shape[0])))
    return np.ascontiguousarray(cv2.resize(img, (w, height_px), interpolation=cv2.INTER_AREA))


def write_episode(rec: SceneRecorder, frames: Sequence[SceneFrame], path: str | Path,
                  events: Sequence[tuple[float, str, str]] = (), meta: Mapping[str, Any] | None = None,
                  label_kind: str = "state") -> Path:
    """The recorder's state trace as a ``dressbot.episode`` file for ``dressbot view``.

    The trace (a state every ``config.episode_interval_s``, plus the captured and final states) is
    resampled onto an even grid of that spacing (:func:`even_grid`; a grid step shows the last state at
    or before its time, so a clock that jumped, e.g. a shoe session's speech, holds the scene instead of
    jumping). Each step stores the scene's ``qpos`` and mocap poses (the model stored with the glove's
    mocap paint proxies hidden), the garments' drawn capsules as ``garment_<k>`` segments (NaN where a
    state has fewer), the true external force on each arm's grasp point (world frame [N]; the arm's
    name) and that point, the label as the state (``label_kind="state"``) or the primitive
    (``"primitive"``). The world cameras' rendered images of ``frames`` (one per sample, e.g. from
    :meth:`SceneRecorder.render`; the external view only when the world has no camera) are stored
    downscaled to ``config.episode_image_px`` high at the first grid step at or after their time.
    ``meta`` gets the framing camera (``view``) and the clock.
    """
    from dataclasses import asdict

    from dressbot.experiments.episode import EpisodeRecorder
    from dressbot.sim.proxies import model_with_proxies_hidden

    if label_kind not in ("state", "primitive"):
        raise InputError(f"label_kind: expected 'state' or 'primitive', got {label_kind!r}")
    states = rec.trace or rec.samples
    if rec.world is None or not states:
        raise InputError(f"{path}: no scene was recorded")
    if len(frames) != len(rec.samples):
        raise InputError(f"{path}: {len(frames)} frames for {len(rec.samples)} samples")
    kept: list[_Sample] = []
    for st in states:  # a clock that stood still: keep the latest state of that instant
        if kept and not st.time_s > kept[-1].time_s:
            kept[-1] = st
        else:
            kept.append(st)
    n_shapes = max(len(st.shapes) for st in kept)
    rgba = [(0.6, 0.6, 0.6, 1.0)] * n_shapes
    for st in reversed(kept):
        for k, (_, _, _, c) in enumerate(st.shapes):
            rgba[k] = tuple(float(v) for v in c)  # type: ignore[assignment]
    arms = list(rec.world.arms)
    views = list(frames[0].images) if frames else []
    cams = [v for v in views if v != "external"] or views
    cfg = rec.config
    meta_out = {"view": asdict(cfg.view), "clock": "simulated" if rec._clock is None else "session",
                **dict(meta or {})}
    er = EpisodeRecorder(segments={f"garment_{k}": ("garment", rgba[k]) for k in range(n_shapes)},
                         force_names=arms, camera_names=cams, model=model_with_proxies_hidden(rec.world),
                         meta=meta_out, jpeg_quality=75)
    times = [st.time_s for st in kept]
    interval = max(cfg.episode_interval_s, (times[-1] - times[0]) / (cfg.max_episode_steps - 1))
    grid, idx = even_grid(times, interval)
    image_at: dict[int, dict[str, U8]] = {}
    for f in frames:
        k = int(np.clip(np.ceil((f.time_s - grid[0]) / interval - 1e-9), 0, len(grid) - 1))
        image_at[k] = {c: _downscale(f.images[c], cfg.episode_image_px) for c in cams}
    for k, (t, i) in enumerate(zip(grid, idx, strict=True)):
        st = kept[int(i)]
        er.record(float(t), qpos=st.qpos, mocap_pos=st.mocap_pos, mocap_quat=st.mocap_quat,
                  segments={f"garment_{j}": (a, b, r) for j, (a, b, r, _) in enumerate(st.shapes)},
                  forces_n={a: st.forces_n[a] for a in arms if a in st.forces_n},
                  force_at_m={a: st.force_at_m[a] for a in arms if a in st.force_at_m},
                  images=image_at.get(k), **{label_kind: st.label or None})
    for t, name, detail in events:
        er.event(float(t), str(name), str(detail))
    return er.save(path)


@dataclass
class TrialPictures:
    """What :func:`write_trial_pictures` wrote."""

    filmstrip: Path
    animation: Path
    n_frames: int
    extra: dict[str, Any] = field(default_factory=dict)


def write_trial_pictures(rec: SceneRecorder, out_dir: str | Path, stem: str, title: str = "",
                         ending: str = "", strip_frames: int = 6,
                         events: Sequence[tuple[float, str, str]] | None = None,
                         label_kind: str = "state") -> TrialPictures:
    """Render a recorder's samples: ``{stem}_filmstrip.png`` (``strip_frames`` evenly spaced samples, the
    first and the last included), ``{stem}.gif`` and, when ``events`` is given (the trial's events, same
    clock as the samples), ``{stem}.episode.npz`` for ``dressbot view`` (every sample, with its rendered
    views as camera images) in ``out_dir``; ``ending`` (e.g. "success", "failure: safety stop") is added to
    the last frame's label; ``label_kind`` says whether the labels name states or primitives (episode)."""
    out = Path(out_dir)
    frames = rec.render()
    if not frames:
        raise InputError(f"{stem}: no scene was recorded (the filmstrip needs a MuJoCo world: --robot sim)")
    if ending:
        last = frames[-1]
        frames[-1] = SceneFrame(last.time_s, f"{last.label} -> END: {ending}" if last.label else f"END: {ending}",
                                last.images)
    strip = [frames[i] for i in evenly_spaced(len(frames), strip_frames)]
    pics = TrialPictures(write_filmstrip(strip, out / f"{stem}_filmstrip.png", title, rec.config.columns),
                         write_animation(frames, out / f"{stem}.gif"), len(frames))
    if events is not None:
        ep = write_episode(rec, frames, out / f"{stem}.episode.npz", [*events, (frames[-1].time_s, "end", ending)],
                           {"task": title, "stem": stem}, label_kind)
        pics.extra["episode"] = ep
    return pics



#: report pictures: smaller and sparser than a ``run`` command's (``dressbot reproduce`` stays fast)
REPORT_HEIGHT_PX = 150
REPORT_INTERVAL_S = 1.0


def report_config(config: FilmstripConfig) -> FilmstripConfig:
    """``config`` at the report's size and interval (same views; the episode trace at the same interval)."""
    from dataclasses import replace

    scale = REPORT_HEIGHT_PX / config.height_px
    width = max(16, round(config.external_width_px * scale))
    interval = max(config.interval_s, REPORT_INTERVAL_S)
    # no episode is written for the report: its trace coincides with the samples (no extra state copies)
    return replace(config, height_px=REPORT_HEIGHT_PX, external_width_px=width, interval_s=interval,
                   max_samples=40, episode_interval_s=interval)


def pick_success_failure(records: Sequence[Mapping[str, Any]], keep: Callable[[Mapping[str, Any]], bool]
                         ) -> tuple[Mapping[str, Any] | None, Mapping[str, Any] | None]:
    """The first successful and the first failed trial record (runner records: ``success``, ``seed`` ...)
    among those ``keep`` accepts (e.g. the main method of the main experiment)."""
    kept = [r for r in records if keep(r)]
    ok = next((r for r in kept if r.get("success")), None)
    bad = next((r for r in kept if not r.get("success")), None)
    return ok, bad


def trial_filmstrip(run: Callable[[SceneRecorder], tuple[str, str]], config: FilmstripConfig, path: str | Path,
                    title: str, frames: int = 4, label: Callable[[SceneRecorder], str] | None = None
                    ) -> tuple[Path, str] | None:
    """Run one trial under :func:`record_scenes` at the report's size and write its filmstrip.

    Args:
        run: runs the trial (the recorder is passed for labels: ``relabel``) and returns (ending, caption),
            e.g. ("failure: safety stop", "seed 7, ours").
        config: the system's filmstrip configuration (scaled with :func:`report_config`).
        path: PNG to write.
        title: the picture's title line (the ending is appended).
        frames: frames in the strip (evenly spaced, first and last included).
        label: a sample's label from the recorder while the trial runs (e.g. the garment's state).

    Returns:
        The PNG and its caption (``caption`` and the ending); None when no world was stepped (a kinematic
        backend).
    """
    import time

    t0 = time.perf_counter()
    holder: list[SceneRecorder] = []
    live = None if label is None else (lambda: label(holder[0]) if holder else "")
    with record_scenes(report_config(config), live) as rec:
        holder.append(rec)
        ending, caption = run(rec)
    if not rec.samples:
        return None
    shots = rec.render(evenly_spaced(len(rec.samples), frames))
    if ending:
        last = shots[-1]
        shots[-1] = SceneFrame(last.time_s, f"{last.label} -> END: {ending}" if last.label else f"END: {ending}",
                               last.images)
    png = write_filmstrip(shots, path, f"{title}: {ending}", columns=2)
    log.info("%s: trial re-run and filmstrip in %.1f s wall", png, time.perf_counter() - t0)
    return png, f"{caption}; ending: {ending}"
