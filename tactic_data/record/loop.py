"""The teleoperation recording loop: episodes start and stop on the trigger, one raw MCAP per episode.

Per 25 ms control tick (paced to the wall clock, as on hardware; a late tick runs at once and the loop catches
up, see pacing.py):
  operator  — the simulated operator turns the task's scripted expert / random play into a leader-arm pose
  teleop    — exoskeleton sample -> clamped joint-velocity command (exoskeleton.LeaderArm, the hardware code)
  robot     — command held for the tick; physics advanced to each joint-sample and camera instant
  streams   — robot joints (joints_hz), camera (fps), skin (driver, 100 Hz), exoskeleton (bus, 250 Hz),
              command (40 Hz) written to the episode's MCAP with their own timestamps
Between episodes the scene is reset, the leader is re-paired with the robot, and the trigger starts the
next episode.
"""

from __future__ import annotations

import gc
import logging
import resource
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from exoskeleton.teleop import ENGAGED
from tactic_data.realtime import lock_memory, realtime_thread
from tactic_data.raw import EpisodeInfo, SessionWriter, next_episode_index, next_episode_path
from tactic_data.record.config import PLAYS, RecordConfig
from tactic_data.record.pacing import Pacer, monotonic_samples
from tactic_data.record.sources import CAMERAS, EXOS, ROBOTS, SKINS

log = logging.getLogger(__name__)
TRIGGERS = ("exo", "auto", "keyboard")
MS = 1_000_000


@dataclass
class EpisodeResult:
    path: str
    task: str
    play: str
    seed: int
    success: bool
    seconds: float  # session (simulated) time recorded
    counts: dict[str, int]
    ticks: dict
    events: list[str] = field(default_factory=list)
    wall_seconds: float = 0.0  # wall-clock time the recording took (== seconds when it keeps real time)
    dropped_at: list[tuple[int, int]] = field(default_factory=list)  # (monotonic ns, lateness ns) of each dropped tick
    late_at: list[tuple[int, int]] = field(default_factory=list)  # ... of each tick caught up after being late


class KeyboardTrigger:
    """Enter on stdin toggles recording (headless terminals without the exoskeleton's handle)."""

    def __init__(self):
        self._presses = 0
        self._lock = threading.Lock()
        threading.Thread(target=self._read, daemon=True, name="keyboard-trigger").start()

    def _read(self) -> None:
        for _ in sys.stdin:
            with self._lock:
                self._presses += 1

    def pressed(self) -> bool:
        with self._lock:
            hit, self._presses = self._presses > 0, max(self._presses - 1, 0)
        return hit


class Recorder:
    def __init__(self, cfg: RecordConfig):
        for name, value, options in (("play", cfg.play, PLAYS), ("trigger", cfg.trigger, TRIGGERS),
                                     ("robot", cfg.robot, ROBOTS), ("camera_source", cfg.camera_source, CAMERAS),
                                     ("skin_source", cfg.skin_source, SKINS), ("exo_source", cfg.exo_source, EXOS)):
            if value not in options:
                raise ValueError(f"record: {name} must be one of {sorted(options)}, got {value!r}")
        if cfg.episodes < 1:
            raise ValueError(f"record: episodes must be >= 1, got {cfg.episodes}")
        self.cfg = cfg
        task = cfg.task
        if cfg.episode_seconds > 0:
            task = _with_time_limit(task, cfg.episode_seconds)
        self.period_ns = int(1e9 / cfg.controller.control_hz)
        self.pacer = Pacer(self.period_ns, int(cfg.catch_up_ms * MS))
        self.robot = ROBOTS[cfg.robot](task, cfg.camera, cfg.controller)
        self.camera = CAMERAS[cfg.camera_source](self.robot, cfg.camera.fps, replay=cfg.replay, topics=cfg.topics)
        self.raw = Path(cfg.raw)
        # Episode i of this run uses scene seed base_seed + i; without a seed, a run goes on from the sessions
        # already in the raw directory (the next one, episode_N, gets seed N) instead of repeating their scenes.
        self.base_seed = int(cfg.seed) if cfg.seed is not None else next_episode_index(self.raw)
        # the skin boards' calibration and noise: the same boards from run to run unless a seed is given
        self.skin = SKINS[cfg.skin_source](cfg.skin, self.pacer.to_session, seed=int(cfg.seed or 0))
        self.exo = EXOS[cfg.exo_source](cfg.exo, self.pacer.to_session)
        self.keyboard = KeyboardTrigger() if cfg.trigger == "keyboard" else None
        self.time_limit_ns = int(self.robot.env.task_cfg.episode_seconds * 1e9)
        self._shift = np.zeros(7)
        self._last_stamp: dict[str, int] = {}
        self._pending: dict[str, list] = {}  # source samples stamped ahead of the simulation (while catching up)

    # ── one control tick ─────────────────────────────────────────────────────────────────────────────
    def _tick(self, t0: int, writer: SessionWriter | None, policy, obs: dict, q_op: np.ndarray,
              trigger: bool | None) -> tuple[dict, np.ndarray]:
        """Advance the session by one period starting at session time ``t0``; returns (obs, leader pose)."""
        started = self.pacer.tick_started(t0)
        q = np.asarray(obs["q"], float)
        if policy is not None:  # the simulated operator moves the leader toward what the expert/random play wants
            dq = np.asarray(policy(obs), float)
            band = self.cfg.operator_band_rad
            q_op = np.clip(q_op + dq * self.period_ns / 1e9, q - band, q + band)
        # The leader's joints read in (-pi, pi]: show teleop the robot's continuous joints in that range
        # (a fixed 2*pi shift per episode; the command is a velocity, so it is the same either way).
        self.exo.pose(q_op - self._shift, trigger)
        cmd = self.exo.command(q - self._shift, time.monotonic_ns())
        applied = self.robot.set_command(cmd.velocity)
        if writer is not None:
            writer.write_action(t0, applied)
        self._advance(t0, writer)
        self.robot.end_control_step()
        obs = self.robot.observe()
        if writer is not None:
            now = self.robot.time_ns
            for t, qe, trig in self._monotonic("exo", self.exo.drain(), now):
                writer.write_exo(t, qe, trig)
            for t, f, st in self._monotonic("tactile", self.skin.drain(), now):
                writer.write_tactile(t, f, st)
        else:
            self.exo.drain()
            self.skin.drain()
        self.pacer.tick_done(started)
        self._last_cmd = cmd
        return obs, q_op

    def _monotonic(self, role: str, samples: list, now: int) -> list:
        out, self._last_stamp[role] = monotonic_samples(samples, self._last_stamp.get(role, -1), now,
                                                        self._pending.setdefault(role, []))
        return out

    def _advance(self, t0: int, writer: SessionWriter | None) -> None:
        """Physics to the end of the tick, stopping at each joint-sample and camera instant.

        Each stretch of physics starts when the wall clock is ``lookahead_ms`` before the stretch's end, so
        the simulation runs at most that far ahead of real time (the skin boards see the forces that early).
        At a camera instant the scene is only snapshotted: the camera's own thread renders it."""
        t_end = t0 + self.period_ns
        j_period = int(1e9 / self.cfg.joints_hz)
        cam_ns = 1e9 / self.camera.fps
        lookahead = int(self.cfg.lookahead_ms * MS)
        t = self.robot.time_ns
        while t < t_end:
            next_j = (t // j_period + 1) * j_period
            k = int(np.floor(t / cam_ns)) + 1
            next_c = int(np.ceil(k * cam_ns / MS)) * MS  # camera instants fall on whole physics steps
            stop = min(next_j, next_c, t_end)
            self.pacer.wait_until(stop - lookahead)
            self.robot.advance_ns(stop - t)
            t = self.robot.time_ns
            self.skin.feed(t, self.robot.pad_forces)
            if writer is None:
                continue
            if t % j_period == 0:
                writer.write_joints(t, *self.robot.joint_state())
            if t == next_c:
                self.camera.capture(t)  # the frame reaches the writer from the camera's thread

    # ── one episode ──────────────────────────────────────────────────────────────────────────────────
    def episode(self, index: int, play: str, bar) -> EpisodeResult | None:
        cfg = self.cfg
        seed = self.base_seed + index
        obs = self.robot.reset(seed)
        self.exo.pair_again()  # the reset moved the robot: the leader must agree with its new pose first
        policy = self.robot.policy(play)
        self.skin.wait_ready()
        self.exo.wait_fresh()
        self.pacer.start(self.robot.time_ns)
        t = self.robot.time_ns
        q_op = np.asarray(obs["q"], float).copy()
        self._shift = _continuous_shift(q_op)
        # Pair the leader with the robot's reset pose (the operator holds it there) until teleop engages.
        deadline = t + int(cfg.engage_timeout_s * 1e9)
        while self.exo.state != "engaged" or t < 4 * self.period_ns:
            obs, q_op = self._tick(t, None, None, obs, q_op, False)
            t += self.period_ns
            if t > deadline:
                raise RuntimeError(f"teleoperation did not engage within {cfg.engage_timeout_s} s "
                                   f"(state {self.exo.state}: {self._last_cmd.reason})")
        self.exo.trigger_events()
        # Start: the operator presses the trigger (or auto / Enter).
        press_ticks = max(1, int(cfg.trigger_press_s * 1e9 / self.period_ns))
        recording_since = None
        pressing = 0
        while recording_since is None:
            if cfg.trigger == "exo":
                pressing = pressing + 1
            pressed = pressing > 0 and pressing <= press_ticks
            obs, q_op = self._tick(t, None, None, obs, q_op, pressed if cfg.trigger == "exo" else False)
            t += self.period_ns
            events = self.exo.trigger_events()
            if cfg.trigger == "auto" or (cfg.trigger == "exo" and any(e.kind == "start" for e in events)) \
                    or (cfg.trigger == "keyboard" and self.keyboard.pressed()):
                recording_since = t
            if t > deadline + int(cfg.start_timeout_s * 1e9):
                raise RuntimeError(f"recording did not start: no trigger press within {cfg.start_timeout_s} s")
        path = next_episode_path(self.raw)
        info = EpisodeInfo(task=self.robot.task_name, play=play, operator=cfg.operator, notes=cfg.notes,
                           source=f"sim/{cfg.camera_source}", seed=seed,
                           extra={"skin": cfg.skin_source, "exo": cfg.exo_source, "trigger": cfg.trigger})
        writer = SessionWriter(path, info, cfg.topics, color_format=cfg.color_format, jpeg_quality=cfg.jpeg_quality)
        try:
            writer.write_camera_info(t, self.camera.K, *self.camera.size)
            writer.write_static_tf(t, self.camera.T_base_camera)
            self.camera.start(writer.write_camera_frame)
        except BaseException:
            writer.abort()
            raise
        self._last_stamp, self._pending = {}, {}
        gc.collect()
        gc.freeze()  # what exists now is never scanned again: shorter collector pauses while recording
        # The control loop runs SCHED_FIFO, so emulators, drivers and the camera thread cannot delay a tick, with
        # its memory locked, so no tick waits on a reclaimed page. Taken here, before the clock starts (locking
        # touches every resident page), and only around the tick loop, since what the thread starts inherits it.
        restore = realtime_thread(cfg.realtime_priority, "record control loop") or (lambda: None)
        unlock = (lock_memory("record control loop") if cfg.lock_memory else None) or (lambda: None)
        success_at = None
        release_at = None
        stop_requested = False
        not_following = 0  # recorded ticks on which teleoperation did not pass the leader on (a hold, pairing)
        try:
            # Opening the file took wall time the session does not see: session time t is now, and samples
            # that arrived meanwhile belong to no tick of the episode.
            self.exo.wait_fresh()  # the collection and the memory lock above held the leader's reader off too
            self.pacer.start(t)
            self.exo.drain()
            self.skin.drain()
            wall_start = time.monotonic()
            faults0 = resource.getrusage(resource.RUSAGE_SELF).ru_majflt
            while True:
                elapsed = t - recording_since
                if self.robot.succeeded and success_at is None:
                    success_at = t
                done = (t >= self.time_limit_ns or (success_at is not None and play == "expert"
                                                    and t - success_at >= cfg.stop_after_success_s * 1e9))
                pressed = None
                if cfg.trigger == "exo":
                    if elapsed < press_ticks * self.period_ns:
                        pressed = True  # still holding the start press
                    elif done and release_at is None:
                        release_at = t
                    if release_at is not None:
                        pressed = t - release_at < press_ticks * self.period_ns
                    else:
                        pressed = pressed or False
                obs, q_op = self._tick(t, writer, policy, obs, q_op, pressed)
                not_following += self._last_cmd.state != ENGAGED
                t += self.period_ns
                bar.update(1)
                events = self.exo.trigger_events()
                if cfg.trigger == "exo":
                    stop_requested = stop_requested or any(e.kind == "stop" for e in events)
                elif cfg.trigger == "keyboard":
                    stop_requested = stop_requested or self.keyboard.pressed() or done
                else:
                    stop_requested = done
                if stop_requested:
                    break
                if t >= self.time_limit_ns and not getattr(self.exo, "simulated", True):
                    break  # a person at the leader: the time limit ends the episode
                if t > self.time_limit_ns + int(5e9):
                    raise RuntimeError("recording did not stop: no trigger release seen")
        except BaseException:
            try:
                self.camera.stop()
            except Exception as exc:  # noqa: BLE001 - the error that stopped the episode is the one to raise
                log.warning("camera stop after a failed episode: %s", exc)
            finally:
                writer.abort()
            raise
        finally:
            restore()
            unlock()
            gc.unfreeze()
        wall = time.monotonic() - wall_start
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_majflt - faults0
        try:
            camera_dropped = self.camera.stop()
        except BaseException:
            writer.abort()
            raise
        # major page faults while recording: each one stalls whichever thread hits it on a disk read
        ticks = {**self.pacer.stats.summary(), "teleop_not_engaged_ticks": not_following,
                 "camera_frames_dropped": camera_dropped, "major_page_faults": faults}
        writer.close(success=self.robot.succeeded, notes=cfg.notes, **{f"tick_{k}": v for k, v in ticks.items()})
        return EpisodeResult(str(path), self.robot.task_name, play, seed, self.robot.succeeded,
                             (t - recording_since) / 1e9, writer.counts, ticks, wall_seconds=wall,
                             dropped_at=list(self.pacer.stats.dropped_at), late_at=list(self.pacer.stats.late_at))

    def run(self) -> list[EpisodeResult]:
        out = []
        plays = ["expert", "random"] if self.cfg.play == "mixed" else [self.cfg.play]
        total = int(self.cfg.episodes * self.time_limit_ns / self.period_ns)
        with tqdm(total=total, desc=f"record {self.robot.task_name}", unit="tick",
                  disable=not self.cfg.progress) as bar:
            for i in range(self.cfg.episodes):
                play = plays[i % len(plays)]
                bar.set_postfix_str(f"episode {i + 1}/{self.cfg.episodes} ({play})")
                res = self.episode(i, play, bar)
                out.append(res)
                log.info("episode %d (%s, seed %d): %s, %.1f s, success=%s, dropped ticks %d, late ticks %d", i, play,
                         res.seed, res.path, res.seconds, res.success, res.ticks["dropped_ticks"], res.ticks["late_ticks"])
        return out

    def close(self) -> None:
        camera_closed = True
        for part in (self.exo, self.skin, self.camera, self.robot):
            if part is self.robot and not camera_closed:
                log.warning("not closing the simulator: the camera's thread may still be rendering it")
                continue
            try:
                part.close()
            except Exception as exc:  # noqa: BLE001 - closing must go on for the others
                log.warning("closing %s: %s", type(part).__name__, exc)
                camera_closed = camera_closed and part is not self.camera


def _continuous_shift(q: np.ndarray) -> np.ndarray:
    """Multiples of 2*pi that bring the continuous joints of ``q`` into (-pi, pi]."""
    from tactic_data.robot import gen3

    cont = np.asarray(gen3.CONTINUOUS, bool)
    return np.where(cont, 2 * np.pi * np.round(q / (2 * np.pi)), 0.0)


def _with_time_limit(task, seconds: float):
    """The task config (a config object, a name or a dict) with its episode time limit replaced."""
    from dataclasses import is_dataclass, replace

    from tactic_data.sim.env import task_config

    if is_dataclass(task):
        return replace(task, episode_seconds=float(seconds))
    return replace(task_config(task), episode_seconds=float(seconds)) if isinstance(task, str) else \
        task_config({**dict(task), "episode_seconds": float(seconds)})
