"""The leader arm as one object: bus + background reader + trigger + teleoperation, with explicit start/stop.

    limits = RobotLimits(lower, upper, velocity)              # from the robot description of the caller
    with LeaderArm(ExoConfig(bus=ExoBusConfig(port=emu.port)), limits) as arm:
        ...
        cmd = arm.command(q_robot, t_ns)        # at 40 Hz: the joint velocities to send (already clamped)
        samples = arm.drain()                   # every exoskeleton sample since the last call (>= 200 Hz)
        events = arm.trigger_events()           # recording start/stop, timestamped
"""

from __future__ import annotations

import threading
import time
from typing import Callable

from exoskeleton.bus import ExoBus, ExoSample
from exoskeleton.calibration import ExoCalibration
from exoskeleton.config import ExoConfig
from exoskeleton.stream import ExoStream, StreamHealth
from exoskeleton.teleop import Command, RobotLimits, TeleopEvent, Teleoperator
from exoskeleton.trigger import Trigger, TriggerEvent


class LeaderArm:
    def __init__(self, cfg: ExoConfig, limits: RobotLimits, calibration: ExoCalibration | None = None,
                 clock: Callable[[], int] = time.monotonic_ns, notify: Callable[[TeleopEvent], None] | None = None):
        self.cfg = cfg
        self.clock = clock
        self.calibration = calibration if calibration is not None else ExoCalibration.load(cfg.calibration)
        self.bus = ExoBus(cfg.bus, clock=clock)
        self.stream = ExoStream(self.bus, cfg.read_rate_hz, on_sample=self._on_sample)
        self.trigger = Trigger(cfg.trigger, self.calibration.trigger_zero_rad)
        self.teleop = Teleoperator(self.calibration, limits, cfg.teleop, notify)
        self._trigger_events: list[TriggerEvent] = []
        self._lock = threading.Lock()

    def start(self) -> "LeaderArm":
        self.bus.connect()
        self.stream.start()
        return self

    def stop(self) -> None:
        self.stream.stop()
        self.bus.disconnect()

    def __enter__(self) -> "LeaderArm":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _on_sample(self, sample: ExoSample) -> None:  # reader thread
        ev = self.trigger.update(sample.trigger, sample.t_ns)
        if ev is not None:
            with self._lock:
                self._trigger_events.append(ev)

    def latest(self) -> ExoSample | None:
        return self.stream.latest()

    def drain(self) -> list[ExoSample]:
        return self.stream.drain()

    def wait_for_sample(self, max_age_s: float, timeout_s: float = 2.0) -> ExoSample | None:
        """The newest sample once it is younger than ``max_age_s``, waiting up to ``timeout_s`` (None then).

        For a caller about to start its control clock after holding the interpreter for a while (a garbage
        collection, locking memory, a scene reset): the reader thread was held off too, and teleoperation's
        first tick would otherwise see a stale sample and hold the robot as if the bus were lost."""
        deadline = time.monotonic() + timeout_s
        while True:
            s = self.stream.latest()
            if s is not None and self.clock() - s.t_ns <= max_age_s * 1e9:
                return s
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.001)

    def trigger_events(self) -> list[TriggerEvent]:
        with self._lock:
            out, self._trigger_events = self._trigger_events, []
        return out

    @property
    def recording(self) -> bool:
        return self.trigger.recording

    def health(self) -> StreamHealth:
        return self.stream.health()

    def command(self, q_robot, t_ns: int) -> Command:
        """One teleoperation tick on the newest sample (holds when it is stale or faulty)."""
        return self.teleop.step(self.stream.latest(), q_robot, t_ns)
