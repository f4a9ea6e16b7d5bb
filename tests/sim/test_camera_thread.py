"""The camera rendered on its own thread: frames show the scene at their capture instant, arrive in order,
and a failing sink or a busy renderer is reported, never silently lost."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from tactic_data.sim import TacticEnv
from tactic_data.sim.camera import CameraThread


@pytest.fixture(scope="module")
def env():
    e = TacticEnv("maze")
    e.reset(seed=0)
    yield e
    e.close()


def _thread(env, **kw) -> CameraThread:
    return CameraThread(env.world, env.task_cfg.camera_pos, env.task_cfg.camera_lookat, **kw)


def test_frames_show_the_scene_at_their_capture_instant(env):
    env.reset(seed=0)
    got = []
    cam = _thread(env)
    try:
        cam.sink = lambda t, rgb, depth: got.append((t, rgb, depth))
        expected = []
        for k in range(3):
            direct = env.render_camera(segmentation=False)  # the scene now, rendered on this thread
            expected.append((env.sim_time_ns, direct.rgb, direct.depth))
            assert cam.capture(env.sim_time_ns)
            env.set_command(np.full(7, 0.8 * (-1) ** k))
            env.advance(60)  # the arm moves on before the render thread gets to the frame
        cam.flush()
    finally:
        cam.close()
    assert [t for t, *_ in got] == [t for t, *_ in expected]
    for (_, rgb, depth), (_, rgb0, depth0) in zip(got, expected):
        assert rgb.shape == rgb0.shape and depth.dtype == np.uint16
        np.testing.assert_array_equal(depth, depth0)
        assert np.mean(np.abs(rgb.astype(int) - rgb0.astype(int))) < 0.5
    assert not np.array_equal(got[0][2], got[-1][2]), "the arm moved between captures: frames must differ"


def test_a_busy_renderer_drops_and_counts_frames(env):
    release = threading.Event()
    cam = _thread(env, slots=1)
    try:
        cam.sink = lambda *_: release.wait(10)
        assert cam.capture(1)
        assert not cam.capture(2)  # the only buffer is still waiting for the sink
        assert cam.dropped == 1 and cam.captured == 1
        release.set()
        cam.flush()
        assert cam.capture(3)
        cam.flush()
    finally:
        release.set()
        cam.close()


def test_a_failing_sink_is_raised_on_the_callers_thread(env):
    cam = _thread(env)
    try:
        def sink(*_):
            raise OSError("disk full")

        cam.sink = sink
        cam.capture(1)
        with pytest.raises(RuntimeError, match="camera render thread failed: disk full"):
            cam.flush()
    finally:
        cam.close()
