"""Suite-wide settings (headless rendering, offline hub) and fixtures shared across areas."""

import os
import signal
import subprocess
import time

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")


@pytest.fixture
def kill_9_when():
    """``kill(cmd, ready, settle_s=0, ended=...)``: start ``cmd``, poll ``ready()`` every 50 ms (at most 300 s),
    wait ``settle_s`` more and SIGKILL it; fails with ``ended`` if the command finished first."""

    def kill(cmd, ready, settle_s: float = 0.0, ended: str = "the command ended before it could be killed"):
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline and proc.poll() is None:
                if ready():
                    break
                time.sleep(0.05)
            time.sleep(settle_s)
            assert proc.poll() is None, ended
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()

    return kill
