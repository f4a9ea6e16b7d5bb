"""The fixed RGB-D camera: RGB (uint8), metric depth (uint16 mm, 0 = invalid) and segmentation classes.

Rendering is headless through EGL (``MUJOCO_GL=egl``; set here if unset). One render pass gives RGB and
depth (read back together); segmentation is a second pass with MuJoCo's id colours, mapped from geoms to
the classes of :data:`tactic_data.sim.world.SEGMENTATION_CLASSES`. Shadows, reflections and multisampling
are off: on software EGL they cost several times the rest of the frame.

Conventions: ``K`` is the OpenCV pinhole matrix (pixel centres at integer coordinates, so
cx = (W - 1) / 2); ``T_base_camera`` is the camera's optical frame (x right, y down, z forward, as
ROS ``*_optical_frame``) in the robot base frame. Depth is the z-depth along the optical axis.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from tactic_data.sim.world import World, focal_px, look_at  # noqa: E402


@dataclass
class CameraFrame:
    """One camera sample, stamped with simulation time."""

    timestamp_ns: int
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) uint16, millimetres, 0 = invalid
    segmentation: np.ndarray | None  # (H, W) uint8 class ids, None when the pass was skipped


class SceneView:
    """What the camera sees of the world, without GL: options, the fixed camera, and scene snapshots.

    :meth:`update` copies the world's current geometry into a scene (``mjv_updateScene``, a few µs), which a
    GL context on any thread can then render while the simulation moves on."""

    def __init__(self, world: World):
        self.world = world
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = 1
        self.opt.geomgroup[5] = 0  # group 5: invisible helpers (sites of pads, goal markers)
        self.opt.sitegroup[:] = 0
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.cam.fixedcamid = world.camera_id

    def new_scene(self) -> mujoco.MjvScene:
        scene = mujoco.MjvScene(self.world.model, maxgeom=2000)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX, mujoco.mjtRndFlag.mjRND_FOG):
            scene.flags[flag] = False
        return scene

    def update(self, scene: mujoco.MjvScene) -> None:
        mujoco.mjv_updateScene(self.world.model, self.world.data, self.opt, None, self.cam,
                               mujoco.mjtCatBit.mjCAT_ALL.value, scene)


class SimCamera:
    """Renders the world's fixed camera. Create after the World; close() frees the GL context."""

    def __init__(self, world: World, camera_pos, camera_lookat):
        self.world = world
        cfg = world.camera_cfg
        self.width, self.height = int(cfg.width), int(cfg.height)
        m = world.model
        if self.width > m.vis.global_.offwidth or self.height > m.vis.global_.offheight:
            raise ValueError(f"camera {self.width}x{self.height} exceeds the offscreen buffer")
        f = focal_px(cfg)
        self.K = np.array([[f, 0.0, (self.width - 1) / 2], [0.0, f, (self.height - 1) / 2], [0.0, 0.0, 1.0]])
        self.T_base_camera = np.eye(4)
        self.T_base_camera[:3, :3] = look_at(camera_pos, camera_lookat)
        self.T_base_camera[:3, 3] = camera_pos
        self.depth_min_mm = cfg.depth_min_m * 1e3
        self.depth_max_mm = cfg.depth_max_m * 1e3
        self.segmentation_default = cfg.segmentation

        try:
            self._gl = mujoco.GLContext(self.width, self.height)
            self._gl.make_current()
            self._con = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100.value)
        except Exception as exc:  # mujoco picked its GL backend at import time
            raise RuntimeError(
                f"cannot create a headless OpenGL context ({exc}); MuJoCo chooses its GL backend when it is "
                f"first imported: set MUJOCO_GL=egl (now {os.environ.get('MUJOCO_GL')!r}) before importing "
                "mujoco, or import tactic_data.sim first") from exc
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._con)
        self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._view = SceneView(world)
        self._scene = self._view.new_scene()
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._seg = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._zbuf = np.empty((self.height, self.width), dtype=np.float32)
        extent = m.stat.extent
        self.znear, self.zfar = m.vis.map.znear * extent, m.vis.map.zfar * extent

    def render(self, segmentation: bool | None = None) -> CameraFrame:
        """Render the current state. ``segmentation=False`` skips the second pass (the fast path)."""
        self._view.update(self._scene)
        rgb, depth, classes = self.render_scene(self._scene, segmentation)
        return CameraFrame(self.world.time_ns, rgb, depth, classes)

    def render_scene(self, scene: mujoco.MjvScene, segmentation: bool | None = None):
        """(rgb, depth mm, classes or None) of a scene snapshot taken by :meth:`SceneView.update`."""
        if self._con is None:
            raise RuntimeError("camera is closed")
        seg = self.segmentation_default if segmentation is None else segmentation
        self._gl.make_current()
        mujoco.mjr_render(self._rect, scene, self._con)
        mujoco.mjr_readPixels(self._rgb, self._zbuf, self._rect, self._con)
        rgb = np.flipud(self._rgb).copy()
        depth = self._depth_mm(np.flipud(self._zbuf))
        classes = self._segmentation(scene) if seg else None
        return rgb, depth, classes

    def _depth_mm(self, z: np.ndarray) -> np.ndarray:
        # Inverse of the projection's depth mapping (as mujoco.Renderer does for mjDEPTH_ZEROFAR).
        near, far = self.znear, self.zfar
        c = -0.5 * (-(far + near) / (far - near)) - 0.5
        dcoef = -0.5 * (-(2.0 * far * near) / (far - near))
        metres = dcoef / (z.astype(np.float64) + c)
        mm = np.rint(metres * 1e3)
        valid = (mm >= self.depth_min_mm) & (mm <= self.depth_max_mm)
        return np.where(valid, mm, 0).astype(np.uint16)

    def _segmentation(self, scene: mujoco.MjvScene) -> np.ndarray:
        flags = scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        try:
            mujoco.mjr_render(self._rect, scene, self._con)
            mujoco.mjr_readPixels(self._seg, None, self._rect, self._con)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
        img = np.flipud(self._seg).astype(np.int32)
        segid = img[..., 0] + (img[..., 1] << 8) + (img[..., 2] << 16)  # 0 = nothing, else scene geom + 1
        ngeom = scene.ngeom
        lut = np.zeros(ngeom + 2, dtype=np.uint8)
        geom_type = mujoco.mjtObj.mjOBJ_GEOM
        for i in range(ngeom):
            g = scene.geoms[i]
            if g.objtype == geom_type and g.segid >= 0:
                lut[g.segid + 1] = self.world.geom_class[g.objid]
        return lut[np.minimum(segid, ngeom + 1)]

    def close(self) -> None:
        if self._con is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
            self._gl.free()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: GL may already be gone
            pass


class CameraThread:
    """The camera rendered on its own thread from scene snapshots: the simulator's counterpart of a camera
    driver's thread, so that rendering never runs inside a control tick.

    :meth:`capture` (called by the control loop at each camera instant) copies the scene into one of
    ``slots`` buffers (``mjv_updateScene``, a few µs) and returns; the thread renders it (MuJoCo releases the
    GIL while rendering and reading back) and hands ``(t_ns, rgb, depth)`` to the current ``sink``. An instant
    that finds every buffer still waiting is dropped and counted, as a camera driver drops the frames a busy
    host does not take. An exception in the thread is re-raised by the next :meth:`capture` or :meth:`flush`.
    The thread owns its GL context (created there; EGL contexts are current on one thread at a time).
    """

    TIMEOUT_S = 30.0  # longest wait for the thread to start, or for the frames in flight to be written

    # 16 buffers (~1 MB each) hold the frames of a 250 ms stall at 60 fps: what the control loop captures while
    # it catches up after a host stall (record's catch_up_ms), while this thread was stopped too
    def __init__(self, world: World, camera_pos, camera_lookat, slots: int = 16):
        import queue
        import threading

        self.view = SceneView(world)
        self.sink = None  # callable (t_ns, rgb, depth); frames arriving while None are rendered and discarded
        self.dropped = 0
        self.captured = 0
        self._free: queue.SimpleQueue = queue.SimpleQueue()
        for _ in range(max(int(slots), 1)):
            self._free.put(self.view.new_scene())
        self._todo: queue.Queue = queue.Queue()
        self._error: BaseException | None = None
        self._error_lock = threading.Lock()
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(world, camera_pos, camera_lookat), daemon=True,
                                        name="camera-render")
        self._thread.start()
        if not self._ready.wait(self.TIMEOUT_S):
            raise RuntimeError(f"camera render thread did not start within {self.TIMEOUT_S:g} s (GL context)")
        self._raise()

    def _run(self, world, camera_pos, camera_lookat) -> None:
        try:
            camera = SimCamera(world, camera_pos, camera_lookat)
        except BaseException as exc:  # noqa: BLE001 - re-raised on the caller's thread
            self._set_error(exc)
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                item = self._todo.get()
                if item is None:
                    return
                t_ns, scene = item
                try:
                    if self._error is None:
                        rgb, depth, _ = camera.render_scene(scene, segmentation=False)
                        if self.sink is not None:
                            self.sink(t_ns, rgb, depth)
                    else:
                        self.dropped += 1  # not rendered after a failure: counted, never silently gone
                except BaseException as exc:  # noqa: BLE001 - re-raised on the caller's thread
                    self._set_error(exc)
                finally:
                    self._free.put(scene)
                    self._todo.task_done()
        finally:
            camera.close()

    def _set_error(self, exc: BaseException) -> None:
        with self._error_lock:
            if self._error is None:
                self._error = exc

    def _raise(self) -> None:
        with self._error_lock:
            exc, self._error = self._error, None
        if exc is not None:
            raise RuntimeError(f"camera render thread failed: {exc}") from exc

    def capture(self, t_ns: int) -> bool:
        """Snapshot the world now as the frame of instant ``t_ns``; False if it was dropped (all buffers busy)."""
        self._raise()
        try:
            scene = self._free.get_nowait()
        except Exception:  # queue.Empty
            self.dropped += 1
            return False
        self.view.update(scene)
        self.captured += 1
        self._todo.put((int(t_ns), scene))
        return True

    def flush(self) -> None:
        """Wait until every captured frame has gone to the sink (at most TIMEOUT_S, then raise)."""
        import time

        deadline = time.monotonic() + self.TIMEOUT_S
        while self._todo.unfinished_tasks:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                self._raise()
                raise RuntimeError(f"camera render thread {'died' if not self._thread.is_alive() else 'hung'} "
                                   f"with {self._todo.unfinished_tasks} frame(s) not written")
            time.sleep(0.001)
        self._raise()

    def close(self) -> bool:
        """Stop the thread; False if it did not stop within TIMEOUT_S (it may still use the model)."""
        if self._thread.is_alive():
            self._todo.put(None)
            self._thread.join(timeout=self.TIMEOUT_S)
        return not self._thread.is_alive()
