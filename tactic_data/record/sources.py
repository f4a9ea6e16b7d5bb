"""The recorder's sources, one registry per role: robot, camera, skin, exoskeleton.

Each is chosen by name in the record config (``robot=sim``, ``camera_source=sim|replay``,
``skin_source=udp|direct``, ``exo_source=emulator``); a hardware backend is one more registry entry with
the same methods. Every sample a source returns is stamped on the session clock (ns).
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Callable

import numpy as np

from tactic_data.raw import TopicMap, read_session

log = logging.getLogger(__name__)
BLOCKING_READ_S = 0.002  # serial read timeout of the leader's bus (see _connect)


# ── robot ──────────────────────────────────────────────────────────────────────────────────────────────────
class SimRobot:
    """The MuJoCo arm and scene of a task; the session clock is simulation time."""

    def __init__(self, task, camera, controller):
        from tactic_data.sim import TacticEnv

        self.env = TacticEnv(task, camera=camera, controller=controller)
        self.task_name = self.env.task_cfg.name

    def reset(self, seed: int) -> dict:
        obs, _ = self.env.reset(seed=seed)
        return obs

    @property
    def time_ns(self) -> int:
        return self.env.sim_time_ns

    def policy(self, play: str) -> Callable[[dict], np.ndarray]:
        from tactic_data.sim import make_expert, make_random_play

        return make_expert(self.env) if play == "expert" else make_random_play(self.env)

    def set_command(self, v) -> np.ndarray:
        applied, _ = self.env.set_command(v)
        return applied

    def advance_ns(self, ns: int) -> None:
        steps = int(round(ns / self.env.world.timestep_ns))
        if steps > 0:
            self.env.advance(steps)

    def observe(self) -> dict:
        return self.env.observe()

    def joint_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, tau) now: the joint-state sample, without the task's observation terms."""
        w = self.env.world
        return w.q, w.dq, w.tau

    def end_control_step(self) -> None:
        self.env.end_control_step()

    @property
    def succeeded(self) -> bool:
        return bool(self.env.succeeded)

    @property
    def pad_forces(self) -> np.ndarray:
        return self.env.world.pad_forces

    def close(self) -> None:
        self.env.close()


ROBOTS = {"sim": SimRobot}


# ── camera ─────────────────────────────────────────────────────────────────────────────────────────────────
class SimCameraSource:
    """Renders the simulator's fixed camera (colour + metric depth; segmentation skipped) on its own thread.

    As a camera driver does on hardware, frames reach the sink from the camera's thread: :meth:`capture` at
    a camera instant only snapshots the scene, so rendering never lengthens a control tick."""

    def __init__(self, robot: SimRobot, fps: float, **_):
        self.robot, self.fps = robot, fps
        self._thread = None
        self._dropped0 = 0

    @property
    def K(self) -> np.ndarray:
        return self.robot.env.K

    @property
    def T_base_camera(self) -> np.ndarray:
        return self.robot.env.T_base_camera

    @property
    def size(self) -> tuple[int, int]:
        c = self.robot.env.camera_cfg
        return c.width, c.height

    def start(self, sink: Callable[[int, np.ndarray, np.ndarray], None]) -> None:
        """Frames captured from now on go to ``sink(t_ns, rgb, depth)`` (called on the camera's thread)."""
        from tactic_data.sim.camera import CameraThread

        if self._thread is None:
            env = self.robot.env
            self._thread = CameraThread(env.world, env.task_cfg.camera_pos, env.task_cfg.camera_lookat)
        self._thread.flush()
        self._thread.sink = sink
        self._dropped0 = self._thread.dropped

    def capture(self, t_ns: int) -> None:
        """The camera's exposure at session instant ``t_ns`` (now)."""
        self._thread.capture(t_ns)

    def stop(self) -> int:
        """Wait for the frames in flight to reach the sink, detach it; returns the frames dropped since start."""
        if self._thread is None:
            return 0
        try:
            self._thread.flush()
        finally:
            self._thread.sink = None
        return self._thread.dropped - self._dropped0

    def close(self) -> None:
        if self._thread is not None:
            if not self._thread.close():
                raise RuntimeError("camera render thread did not stop; the simulator is left open for it")
            self._thread = None


class ReplayCameraSource:
    """Colour and depth of a recorded MCAP session, replayed on the session clock (looped)."""

    def __init__(self, robot, fps: float, replay: str = "", topics: TopicMap | None = None, **_):
        if not replay:
            raise ValueError("camera_source=replay needs replay=<path of an MCAP session>")
        s = read_session(Path(replay), topics or TopicMap())
        self.rgb, self.depth = s.stream("rgb"), s.stream("depth")
        self.fps = fps
        first = self.rgb.frame(0)
        self._size = (first.shape[1], first.shape[0])
        self.K = s.K if s.K is not None else np.array([[first.shape[1], 0, first.shape[1] / 2],
                                                       [0, first.shape[1], first.shape[0] / 2], [0, 0, 1.0]])
        self.T_base_camera = s.extrinsics if s.extrinsics is not None else np.eye(4)
        self._t0 = int(self.rgb.stamps[0])
        self._span = max(int(self.rgb.stamps[-1]) - self._t0, 1)
        self._sink = None

    @property
    def size(self) -> tuple[int, int]:
        return self._size

    def frame(self, t_ns: int) -> tuple[np.ndarray, np.ndarray]:
        rel = self._t0 + (t_ns % self._span)
        i = max(int(np.searchsorted(self.rgb.stamps, rel, side="right")) - 1, 0)
        j = max(int(np.searchsorted(self.depth.stamps, rel, side="right")) - 1, 0)
        return self.rgb.frame(i), self.depth.frame(j)

    def start(self, sink: Callable[[int, np.ndarray, np.ndarray], None]) -> None:
        self._sink = sink

    def capture(self, t_ns: int) -> None:
        if self._sink is not None:
            self._sink(t_ns, *self.frame(t_ns))

    def stop(self) -> int:
        self._sink = None
        return 0

    def close(self) -> None:
        pass


CAMERAS = {"sim": SimCameraSource, "replay": ReplayCameraSource}


# ── skin ───────────────────────────────────────────────────────────────────────────────────────────────────
class UdpSkin:
    """The 4-board emulator on loopback, fed the simulator's pad forces, into the UDP driver (100 Hz out).

    The boards run in their own process (:mod:`tactic_data.record.skin_boards`; real boards are off the
    recorder's CPU and GIL too); the forces reach them through a memory-mapped file. The driver is the
    hardware driver, in the recorder's process.
    """

    def __init__(self, cfg, to_session: Callable[[int], int], seed: int = 0):
        from dataclasses import replace

        from tactic_data.skin import N_PADS, SkinDriver, random_calibration

        e = cfg.emulator
        truth = random_calibration(e.seed + seed)
        drv_cfg = replace(cfg.driver, bind_port=cfg.driver.bind_port)
        self.driver = SkinDriver(drv_cfg, truth).start()
        shm = Path("/dev/shm") if Path("/dev/shm").is_dir() else None
        fd, self._forces_path = tempfile.mkstemp(prefix="tactic-skin-", suffix=".f64", dir=shm)
        os.close(fd)
        self._view = np.memmap(self._forces_path, dtype=np.float64, mode="w+", shape=(N_PADS,))
        host, port = self.driver.address[:2]
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "tactic_data.record.skin_boards", "--forces", self._forces_path, "--host", host,
             "--port", str(port), "--calibration-seed", str(e.seed + seed), "--rate", str(e.rate_hz),
             "--noise", str(e.noise_lsb), "--battery", str(e.battery_mv), "--seed", str(e.seed)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        line = self._proc.stdout.readline().strip()
        if line != "ready":
            self.close()
            raise RuntimeError(f"skin boards process did not start (said {line!r})")
        os.unlink(self._forces_path)  # both sides hold the mapping; nothing is left behind, even after kill -9
        self.to_session = to_session

    def feed(self, t_ns: int, forces: np.ndarray) -> None:
        self._view[:] = np.maximum(forces, 0.0)

    def drain(self) -> list[tuple[int, np.ndarray, np.ndarray]]:
        return [(self.to_session(f.t_ns), f.forces, np.minimum(f.status, 255).astype(np.uint8))
                for f in self.driver.drain()]

    def wait_ready(self, timeout_s: float = 5.0) -> None:
        import time

        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            f = self.driver.latest()
            if f is not None and np.all(np.isfinite(f.forces)):
                self.driver.drain()
                return
            time.sleep(0.02)
        raise RuntimeError(f"skin driver produced no valid frame within {timeout_s} s (state: {self.driver.state()})")

    def close(self) -> None:
        proc = getattr(self, "_proc", None)
        if proc is not None:
            proc.stdin.close()
            try:
                proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5.0)
            proc.stdout.close()
        Path(self._forces_path).unlink(missing_ok=True)
        self.driver.stop()


class DirectSkin:
    """The simulator's pad forces sampled at 100 Hz on the session clock (no UDP, no filtering)."""

    def __init__(self, cfg, to_session: Callable[[int], int], seed: int = 0, rate_hz: float = 100.0):
        self.period = int(1e9 / rate_hz)
        self._next = None
        self._out: list = []

    def feed(self, t_ns: int, forces: np.ndarray) -> None:
        if self._next is None:
            self._next = t_ns
        if t_ns >= self._next:
            self._out.append((t_ns, np.asarray(forces, float).copy(), np.zeros(len(forces), np.uint8)))
            self._next += self.period * max(1, (t_ns - self._next) // self.period + 1)

    def drain(self) -> list:
        out, self._out = self._out, []
        return out

    def wait_ready(self, timeout_s: float = 5.0) -> None:
        self._next = None

    def close(self) -> None:
        pass


SKINS = {"udp": UdpSkin, "direct": DirectSkin}


# ── exoskeleton ───────────────────────────────────────────────────────────────────────────────────────────
class EmulatedExo:
    """The leader arm's servos emulated on a pty, read by the real bus/teleop code (exoskeleton.LeaderArm).

    The simulated operator poses the leader (robot joint angles -> servo angles through the calibration)
    and works the trigger; what teleoperation sends the robot is what the hardware path would send.
    """

    simulated = True

    def __init__(self, cfg, to_session: Callable[[int], int]):
        from dataclasses import replace

        from exoskeleton import ExoCalibration
        from exoskeleton.emulator import EmulatorProcess
        from exoskeleton.leader import LeaderArm
        from tactic_data.exo_stage import gen3_limits

        # The servos in their own process, as real servos are off the recorder's GIL.
        self.emulator = EmulatorProcess(angles=[0.3] * 7 + [0.0]).start()
        # The emulated leader's servos read 0.3 rad per joint at the robot's zero pose (any offsets do).
        self.calibration = ExoCalibration.from_posture(0.3 * np.ones(7), 0.0, np.zeros(7), cfg.joint_directions,
                                                       cfg.joint_scales)
        exo_cfg = replace(cfg, bus=replace(cfg.bus, port=self.emulator.port))
        self.arm = LeaderArm(exo_cfg, gen3_limits(), self.calibration)
        _connect(self.arm.bus)
        self.arm.stream.start()  # what LeaderArm.start does, with the bus connected as above
        self.to_session = to_session
        self._press_rad = cfg.trigger.press_rad * cfg.trigger.direction
        self._trigger = 0.0
        self._pose = np.zeros(7)
        self._refused: list[str] = []
        threading.Thread(target=self._acks, name="exo-emulator-acks", daemon=True).start()

    def _acks(self) -> None:
        """The emulator acknowledges every pose; read them here so the control tick never waits on them."""
        out = self.emulator.proc.stdout
        for line in out:
            try:
                reply = json.loads(line)
            except ValueError:
                reply = {"ok": False, "error": f"unreadable reply {line!r}"}
            if not reply.get("ok"):
                self._refused.append(str(reply.get("error")))

    def pose(self, q_robot: np.ndarray, trigger_pressed: bool | None = None) -> None:
        """The operator holds the leader at ``q_robot`` (robot joint angles) and the trigger pressed or not."""
        if self._refused:
            raise RuntimeError(f"exoskeleton emulator refused a pose: {self._refused[0]}")
        if trigger_pressed is not None:
            self._trigger = 1.5 * self._press_rad if trigger_pressed else 0.0
        self._pose = np.asarray(q_robot, float)
        msg = {"angles": [*map(float, self.calibration.to_exo(self._pose)), float(self._trigger)]}
        stdin = self.emulator.proc.stdin
        stdin.write(json.dumps(msg) + "\n")
        stdin.flush()

    def command(self, q_robot, wall_ns: int):
        return self.arm.command(q_robot, wall_ns)

    def drain(self) -> list[tuple[int, np.ndarray, float]]:
        return [(self.to_session(s.t_ns), self.calibration.to_robot(s.joints),
                 float(s.trigger - self.calibration.trigger_zero_rad)) for s in self.arm.drain()]

    def trigger_events(self):
        return self.arm.trigger_events()

    def pair_again(self) -> None:
        """The scene was reset (the robot is in a new pose): teleoperation pairs again before it follows."""
        self.arm.teleop.pair_again()

    def wait_fresh(self) -> None:
        """Wait (up to 2 s) for a sample no older than two read periods, so that the control clock starts on
        a live leader; after the timeout teleoperation's own staleness check holds the robot."""
        if self.arm.wait_for_sample(2.0 / self.arm.cfg.read_rate_hz) is None:
            log.warning("exoskeleton: no fresh sample within 2 s (%s); the robot holds until one arrives",
                        self.arm.health().last_error or "no read error")

    @property
    def state(self) -> str:
        return self.arm.teleop.state

    def close(self) -> None:
        self.arm.stop()
        self.emulator.stop()


class DynamixelExo(EmulatedExo):
    """The real leader arm on a Dynamixel port (``exo=hardware``: ``exo.bus.port``, calibration file
    ``exo.calibration`` from `tactic exo-calibrate`). A person teleoperates: the simulated operator's
    poses are not applied, and the trigger is the handle's."""

    simulated = False

    def __init__(self, cfg, to_session: Callable[[int], int]):
        from exoskeleton import ExoCalibration
        from exoskeleton.leader import LeaderArm
        from tactic_data.exo_stage import gen3_limits

        if not cfg.bus.port:
            raise ValueError("exo_source=dynamixel needs the leader's serial port: exo=hardware or exo.bus.port=/dev/...")
        if not Path(cfg.calibration).is_file():
            raise FileNotFoundError(f"exo_source=dynamixel: no exoskeleton calibration {cfg.calibration!r} "
                                    "(run `tactic exo-calibrate`, or set exo.calibration=<file>)")
        self.calibration = ExoCalibration.load(cfg.calibration)
        self.arm = LeaderArm(cfg, gen3_limits(), self.calibration)
        _connect(self.arm.bus)
        self.arm.stream.start()
        self.to_session = to_session

    def pose(self, q_robot: np.ndarray, trigger_pressed: bool | None = None) -> None:
        pass  # the person holds the leader

    def close(self) -> None:
        self.arm.stop()


def _connect(bus, attempts: int = 3) -> None:
    """Connect the leader's bus (a few tries: on a loaded machine the servos' process can miss a reply
    during configuration) and make its reads block instead of spin.

    dynamixel_sdk opens the port with a zero read timeout and polls it until the status packet is in,
    which holds the GIL for the whole reply time and starves the control loop; a short blocking read
    waits in select() with the GIL released and leaves the SDK's own packet timeout in charge.
    """
    from exoskeleton.bus import ExoBusError

    for attempt in range(attempts):
        try:
            bus.connect()
            break
        except ExoBusError as exc:
            if attempt == attempts - 1:
                raise
            log.warning("exoskeleton bus: %s; retrying", exc)
    bus.port.ser.timeout = BLOCKING_READ_S


EXOS = {"emulator": EmulatedExo, "dynamixel": DynamixelExo}
