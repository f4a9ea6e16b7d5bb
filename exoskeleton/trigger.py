"""The trigger handle: its servo angle crossing a threshold (with hysteresis) starts and stops recording."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from exoskeleton.config import TriggerConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TriggerEvent:
    t_ns: int  # timestamp of the sample that crossed the threshold
    kind: str  # "start" or "stop" (recording)
    angle_rad: float  # trigger angle from released at that sample


class Trigger:
    """``update(angle, t_ns)`` per sample; returns a TriggerEvent when recording starts or stops.

    Pressed once the angle exceeds ``press_rad``; released again only below ``release_rad``, so noise
    around one threshold cannot chatter. In ``toggle`` mode each press flips recording; in ``hold`` mode
    recording lasts while pressed.
    """

    def __init__(self, cfg: TriggerConfig, zero_rad: float = 0.0):
        if not cfg.release_rad < cfg.press_rad:
            raise ValueError(f"trigger release_rad ({cfg.release_rad}) must be below press_rad ({cfg.press_rad})")
        if cfg.mode not in ("toggle", "hold"):
            raise ValueError(f"trigger mode must be 'toggle' or 'hold', got {cfg.mode!r}")
        if cfg.direction not in (1, -1):
            raise ValueError(f"trigger direction must be +1 or -1, got {cfg.direction!r}")
        self.cfg, self.zero = cfg, zero_rad
        self.pressed = False
        self.recording = False
        self.events: list[TriggerEvent] = []

    def update(self, servo_angle_rad: float, t_ns: int) -> TriggerEvent | None:
        a = self.cfg.direction * (servo_angle_rad - self.zero)
        event = None
        if not self.pressed and a > self.cfg.press_rad:
            self.pressed = True
            if self.cfg.mode == "hold" or not self.recording:
                event = self._set(True, t_ns, a)
            else:
                event = self._set(False, t_ns, a)
        elif self.pressed and a < self.cfg.release_rad:
            self.pressed = False
            if self.cfg.mode == "hold":
                event = self._set(False, t_ns, a)
        return event

    def _set(self, recording: bool, t_ns: int, a: float) -> TriggerEvent:
        self.recording = recording
        ev = TriggerEvent(t_ns, "start" if recording else "stop", a)
        self.events.append(ev)
        log.info("trigger: %s recording at t=%d ns", ev.kind, t_ns)
        return ev
