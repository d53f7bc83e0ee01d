"""Offscreen rendering: the OpenGL backend choice and a fast RGB-D renderer for fixed-size cameras.

MuJoCo reads ``MUJOCO_GL`` when its rendering module is first imported, so :func:`configure_gl` must
run before ``mujoco.Renderer`` is used; :mod:`dressbot.sim` calls it on import. A backend chosen by the
user (``MUJOCO_GL`` already set) is respected.

:class:`CameraRenderer` gives the same pixels as ``mujoco.Renderer`` (RGB bit for bit, depth within
float32 rounding) at less cost on a software GL stack (Mesa llvmpipe):

* its framebuffers are exactly the image size, not the model's ``offwidth x offheight`` maximum;
* depth is drawn into a second, single-sample context. MuJoCo draws depth in segmentation mode, which
  switches multisampling off, so a multisample buffer only adds samples to clear and resolve;
* the depth buffer is read into a preallocated float32 array and linearised in float32 (one pass,
  no float64 temporaries);
* one scene update serves both images of :meth:`CameraRenderer.rgbd`.
"""

from __future__ import annotations

import functools
import os
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError, RenderError
from dressbot.core.gl import configure_gl

__all__ = ["CameraRenderer", "RGBDFrame", "configure_gl", "make_camera_renderer", "make_renderer"]

_HINT = ("install Mesa's EGL or OSMesa (scripts/setup.sh does: libegl1, libosmesa6) "
         "or set MUJOCO_GL=egl|osmesa")


def make_renderer(model: object, height: int, width: int) -> object:
    """A ``mujoco.Renderer`` of the given size, or a clear :class:`RenderError` when no GL backend works."""
    import mujoco

    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # the GL stack raises many kinds of errors
        raise RenderError(
            f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: {exc}", hint=_HINT,
        ) from None


def make_camera_renderer(model: Any, height: int, width: int) -> CameraRenderer:
    """A :class:`CameraRenderer` of the given size, or a clear :class:`RenderError` when no GL backend works."""
    if height < 1 or width < 1:
        raise InputError(f"image size: height and width must be >= 1 px, got {height} x {width}")
    return CameraRenderer(model, height, width)


def release_thread_context() -> None:
    """Leave no GL context current in the calling thread, so that another thread can make it current.

    An EGL context is current in one thread at a time and stays current in a thread that rendered last
    (even one that has ended). Code that renders from one thread and then hands the scene to another (the
    lock-step controller policy of ``dressbot.envs``) calls this at each hand-off. Only EGL needs it;
    without a loaded EGL display it does nothing.
    """
    import sys

    egl = sys.modules.get("mujoco.egl")
    if egl is None or getattr(egl, "EGL_DISPLAY", None) is None:
        return
    lib = egl.EGL
    lib.eglMakeCurrent(egl.EGL_DISPLAY, lib.EGL_NO_SURFACE, lib.EGL_NO_SURFACE, lib.EGL_NO_CONTEXT)


class RGBDFrame(NamedTuple):
    """An RGB image (H, W, 3) uint8 and its depth image (H, W) float32 [m] of the same instant and view."""

    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]


@functools.lru_cache(maxsize=4)
def _owned(cls: type) -> type:
    """``cls`` (a MuJoCo GLContext class) without its own ``__del__``: its owner frees it, in order.

    Under cyclic garbage collection the GL context could otherwise be freed before the MuJoCo render
    context that lives in it (``mujoco.Renderer`` guards against the same thing).
    """
    return type(f"_Owned{cls.__name__}", (cls,), {"__del__": lambda self: None})


class _Target:
    """One GL context with one MuJoCo render context whose offscreen buffers are exactly (H, W)."""

    def __init__(self, model: Any, height: int, width: int, samples: int) -> None:
        import mujoco
        from mujoco.rendering.classic import gl_context

        self.gl: Any = None
        self.con: Any = None
        try:
            self.gl = _owned(gl_context.GLContext)(width, height)
            self.gl.make_current()
            vis = model.vis
            saved = (vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples)
            # MjrContext sizes its buffers from the model: set them for the time of the call only
            vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples = width, height, samples
            try:
                self.con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
            finally:
                vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples = saved
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.con)
            self.con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        except Exception as exc:  # the GL stack raises many kinds of errors
            self.close()
            raise RenderError(
                f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: {exc}", hint=_HINT,
            ) from None

    def close(self) -> None:
        if self.con is not None and self.gl is not None:
            with self.gl.as_current():
                self.con.free()
        self.con = None
        if self.gl is not None:
            self.gl.free()
        self.gl = None


class CameraRenderer:
    """RGB and metric depth images (H, W) of a MuJoCo model's scene, from a model camera or a free camera.

    The images equal ``mujoco.Renderer``'s of the same size: RGB bit for bit (same multisampling), depth
    within float32 rounding (MuJoCo's reverse-z linearisation, evaluated in float32). Depth is the
    distance along the optical axis [m]; pixels with nothing drawn read the far plane
    ``model.vis.map.zfar * model.stat.extent``. Callers own the returned arrays.

    Two GL contexts are created lazily, one for colour (the model's ``offsamples``) and one for depth
    (single sample). A context is current in one thread at a time: render from one thread, or guard.

    Args:
        model: the ``mujoco.MjModel``.
        height, width: image size [px].
        max_geom: capacity of the scene (geoms).
    """

    def __init__(self, model: Any, height: int, width: int, max_geom: int = 10000) -> None:
        import mujoco

        self._mj = mujoco
        self.model = model
        self.height = int(height)
        self.width = int(width)
        self.scene = mujoco.MjvScene(model, maxgeom=max_geom)
        self._option = mujoco.MjvOption()
        self._fixed = mujoco.MjvCamera()
        self._fixed.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._colour: _Target | None = None
        self._depth: _Target | None = None
        # read-back buffers (OpenGL rows: bottom row first), reused every frame
        self._rgb_gl = np.zeros((self.height, self.width, 3), dtype=np.uint8)
        self._z_gl = np.zeros((self.height, self.width), dtype=np.float32)
        self._closed = False

    # -- scene ---------------------------------------------------------------------------------------
    def update_scene(self, data: Any, camera: int | Any, scene_option: Any = None) -> None:
        """Fill the scene from ``data`` as seen by ``camera`` (model camera id or a ``mujoco.MjvCamera``)."""
        mj = self._mj
        if isinstance(camera, mj.MjvCamera):
            cam = camera
        else:
            cam_id = int(camera)
            if not 0 <= cam_id < self.model.ncam:
                raise InputError(f"camera: id {cam_id} is not a camera of the model (0..{self.model.ncam - 1})")
            self._fixed.fixedcamid = cam_id
            cam = self._fixed
        mj.mjv_updateScene(self.model, data, scene_option if scene_option is not None else self._option, None,
                           cam, mj.mjtCatBit.mjCAT_ALL.value, self.scene)

    # -- images of the current scene -------------------------------------------------------------------
    def render_rgb(self) -> NDArray[np.uint8]:
        """RGB image (H, W, 3) uint8 of the current scene (as filled by :meth:`update_scene`)."""
        target = self._draw(depth=False)
        self._mj.mjr_readPixels(self._rgb_gl, None, self._rect, target.con)
        return self._rgb_gl[::-1].copy()

    def render_depth(self) -> NDArray[np.float32]:
        """Depth image (H, W) float32 [m] of the current scene (far plane where nothing is drawn)."""
        target = self._draw(depth=True)
        self._mj.mjr_readPixels(None, self._z_gl, self._rect, target.con)
        return self._linearise(self._z_gl[::-1])

    def _draw(self, depth: bool) -> Any:
        """Draw the current scene into the colour or the depth context (left current for the readback).

        As ``mujoco.Renderer``, depth is drawn in segmentation mode (flat, unlit, no multisampling)."""
        mj = self._mj
        target = self._target(depth=depth)
        flags = self.scene.flags
        seg, idc = mj.mjtRndFlag.mjRND_SEGMENT, mj.mjtRndFlag.mjRND_IDCOLOR
        saved = (flags[seg], flags[idc])
        flags[seg] = flags[idc] = 1 if depth else 0
        try:
            target.gl.make_current()
            mj.mjr_render(self._rect, self.scene, target.con)
        finally:
            flags[seg], flags[idc] = saved
        return target

    # -- one call per frame ------------------------------------------------------------------------------
    def rgb(self, data: Any, camera: int | Any, scene_option: Any = None) -> NDArray[np.uint8]:
        """RGB image (H, W, 3) uint8 of ``data`` seen by ``camera`` (id or ``mujoco.MjvCamera``)."""
        self.update_scene(data, camera, scene_option)
        return self.render_rgb()

    def depth(self, data: Any, camera: int | Any, scene_option: Any = None) -> NDArray[np.float32]:
        """Depth image (H, W) float32 [m] of ``data`` seen by ``camera`` (id or ``mujoco.MjvCamera``)."""
        self.update_scene(data, camera, scene_option)
        return self.render_depth()

    def rgbd(self, data: Any, camera: int | Any, scene_option: Any = None) -> RGBDFrame:
        """RGB (H, W, 3) uint8 and depth (H, W) float32 [m] of one scene update."""
        self.update_scene(data, camera, scene_option)
        return RGBDFrame(self.render_rgb(), self.render_depth())

    def close(self) -> None:
        """Release the GL contexts (the renderer may not be used afterwards)."""
        for target in (self._colour, self._depth):
            if target is not None:
                target.close()
        self._colour = self._depth = None
        self._closed = True

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: GL may already be gone
            pass

    # -- internals ---------------------------------------------------------------------------------------
    def _target(self, depth: bool) -> _Target:
        if self._closed:
            raise RenderError("this renderer was closed", hint="create a new one (World.close() closes cameras)")
        if depth:
            if self._depth is None:
                self._depth = _Target(self.model, self.height, self.width, samples=0)
            return self._depth
        if self._colour is None:
            self._colour = _Target(self.model, self.height, self.width, samples=int(self.model.vis.quality.offsamples))
        return self._colour

    def _linearise(self, z_ndc: NDArray[np.float32]) -> NDArray[np.float32]:
        """Metric depth (H, W) float32 [m] from reverse-z window depth (1 at near, 0 at far)."""
        extent = self.model.stat.extent
        # coefficients in float32, as glFrustum forms them (and as mujoco.Renderer does)
        znear = np.float32(self.model.vis.map.znear * extent)
        zfar = np.float32(self.model.vis.map.zfar * extent)
        out = np.empty_like(z_ndc)  # fully written by the ufuncs below
        if self.scene.camera[0].orthographic:
            np.multiply(z_ndc, zfar - znear, out=out)
            np.subtract(zfar, out, out=out)
            return out
        c_coef = -(zfar + znear) / (zfar - znear)
        d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)  # reverse z: [near, far] -> [1, 0]
        d_coef = np.float32(-0.5) * d_coef
        np.add(z_ndc, c_coef, out=out)
        np.divide(d_coef, out, out=out)  # z_lin = d / (z + c) = far near / (z (far - near) + near)
        return out
