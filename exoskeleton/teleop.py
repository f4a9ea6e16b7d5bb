"""Teleoperation: exoskeleton joints -> robot joint targets -> clamped joint-velocity commands at 40 Hz.

:class:`Teleoperator` is a state machine called once per control tick with the newest exoskeleton
sample and the robot's measured joint angles; it returns the :class:`Command` actually to send.

    PAIRING ──(all |target - q| <= tol)──► ENGAGED ──(fault)──► HOLD ──(fault cleared)──► PAIRING
       │  approach: robot moves toward the exoskeleton at <= approach_speed (never a jump)
       └─ refuse (too far, or pair_mode=refuse): zero command + per-joint deltas

Faults that hold the robot (zero velocity): a target step beyond ``max_target_step_rad`` between two
ticks, no exoskeleton sample younger than ``stale_timeout_s`` (bus lost), a servo hardware error. Each
is logged and passed to ``notify`` (the operator's display). The robot's limits come from the caller.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from exoskeleton.bus import ExoSample
from exoskeleton.calibration import ExoCalibration
from exoskeleton.config import TeleopConfig
from exoskeleton.protocol import describe_hardware_error

log = logging.getLogger(__name__)

PAIRING, ENGAGED, HOLD, REFUSED = "pairing", "engaged", "hold", "refused"


@dataclass(frozen=True)
class RobotLimits:
    """Joint limits of the follower robot (e.g. from tactic_data.robot.gen3), passed in by the caller."""

    lower: np.ndarray  # (7,) rad
    upper: np.ndarray  # (7,) rad
    velocity: np.ndarray  # (7,) rad/s (symmetric)
    # (7,) bool: joints that turn without end (a Gen3's 1, 3, 5, 7; their position limits are soft). The
    # leader reads them modulo a turn, so teleop follows them across the wrap instead of seeing a jump.
    continuous: np.ndarray | None = None

    def __post_init__(self):
        for name in ("lower", "upper", "velocity"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (7,):
                raise ValueError(f"RobotLimits.{name} must have 7 values, got shape {a.shape}")
            object.__setattr__(self, name, a)
        c = np.zeros(7, bool) if self.continuous is None else np.asarray(self.continuous, dtype=bool)
        if c.shape != (7,):
            raise ValueError(f"RobotLimits.continuous must have 7 values, got shape {c.shape}")
        object.__setattr__(self, "continuous", c)
        if np.any(self.lower >= self.upper) or np.any(self.velocity <= 0):
            raise ValueError("RobotLimits need lower < upper and velocity > 0 on every joint")


@dataclass(frozen=True)
class TeleopEvent:
    t_ns: int
    kind: str  # engaged, approaching, pairing_refused, hold_target_step, hold_bus_lost, hold_hardware_error
    message: str
    data: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Command:
    """What was sent to the robot this tick."""

    t_ns: int
    velocity: np.ndarray  # (7,) rad/s actually commanded (after every clamp)
    target: np.ndarray | None  # (7,) clamped joint target from the exoskeleton (None without a usable sample)
    state: str  # PAIRING / ENGAGED / HOLD / REFUSED after this tick
    clamped: np.ndarray  # (7,) bool: the velocity was limited on this joint
    reason: str = ""  # why the robot holds, if it does


class Teleoperator:
    def __init__(self, calibration: ExoCalibration, limits: RobotLimits, cfg: TeleopConfig | None = None,
                 notify: Callable[[TeleopEvent], None] | None = None):
        self.cfg = cfg or TeleopConfig()
        if self.cfg.pair_mode not in ("approach", "refuse"):
            raise ValueError(f"pair_mode must be 'approach' or 'refuse', got {self.cfg.pair_mode!r}")
        if self.cfg.rate_hz <= 0 or not 0 < self.cfg.velocity_scale <= 1:
            raise ValueError("rate_hz must be > 0 and velocity_scale in (0, 1]")
        self.calibration, self.limits, self.notify = calibration, limits, notify
        gain = np.abs([j.direction * j.scale for j in calibration.joints])
        if np.any(limits.continuous & (self.cfg.max_target_step_rad >= np.pi * gain)):
            raise ValueError(f"max_target_step_rad ({self.cfg.max_target_step_rad}) must be under half a turn of "
                             "the continuous joints, or a jump on them could never be told from a wrap")
        self.dt = 1.0 / self.cfg.rate_hz
        m = self.cfg.position_margin_rad
        self.lo, self.hi = limits.lower + m, limits.upper - m
        # velocity bound per joint: the robot's limit (scaled) and the per-tick step bound
        self.vmax = np.minimum(limits.velocity * self.cfg.velocity_scale, self.cfg.max_command_step_rad * self.cfg.rate_hz)
        self.state = PAIRING
        self.events: list[TeleopEvent] = []
        self._last_target: np.ndarray | None = None
        self._hold_kind = self._hold_reason = ""
        self._approach_announced = False

    # -- public ---------------------------------------------------------------------------------------------
    def target(self, sample: ExoSample, near=None) -> np.ndarray:
        """Robot joint target of an exoskeleton sample, inside the position limits. A continuous joint reads
        modulo one turn of the leader; given ``near`` (7 rad), its target is the turn closest to it."""
        q = self.calibration.to_robot(sample.joints)
        cont = self.limits.continuous
        if near is not None and cont.any():
            period = 2 * np.pi * np.abs([j.direction * j.scale for j in self.calibration.joints])
            near = np.asarray(near, dtype=float)
            q = np.where(cont, near + (q - near + period / 2) % period - period / 2, q)
        return np.clip(q, self.lo, self.hi)

    def pairing_deltas(self, sample: ExoSample, q_robot) -> np.ndarray:
        return self.target(sample, q_robot) - np.asarray(q_robot, dtype=float)

    def _reference(self, q: np.ndarray) -> np.ndarray:
        """Where a continuous joint's target is sought: the last target while tracking, else the robot."""
        return self._last_target if self.state == ENGAGED and self._last_target is not None else q

    def step(self, sample: ExoSample | None, q_robot, t_ns: int) -> Command:
        q = np.asarray(q_robot, dtype=float)
        fault = self._fault(sample, t_ns, q)
        if fault:
            return self._hold(t_ns, *fault)
        target = self.target(sample, self._reference(q))
        if self.state == HOLD:
            if not self.cfg.auto_repair:
                return self._zero(t_ns, target, self._hold_reason)
            self.state = PAIRING
        if self.state in (PAIRING, REFUSED):
            cmd = self._pair(target, q, t_ns)
        else:
            cmd = self._track(target, q, t_ns)
        self._last_target = target
        return cmd

    def resume(self) -> None:
        """Leave a hold manually (with ``auto_repair=False``): pairing starts again, never a jump."""
        if self.state == HOLD:
            self.pair_again()

    def pair_again(self) -> None:
        """Start pairing afresh, whatever the state: the robot was moved by something other than teleoperation
        (a simulated scene reset puts it in a new pose), so it follows the leader only once the two agree
        again. Without this the leader's move to the new pose reads as a target jump and holds the robot."""
        self.state = PAIRING
        self._last_target = None
        self._approach_announced = False

    # -- phases -----------------------------------------------------------------------------------------
    def _fault(self, sample: ExoSample | None, t_ns: int, q: np.ndarray) -> tuple[str, str, dict] | None:
        if sample is None or t_ns - sample.t_ns > self.cfg.stale_timeout_s * 1e9:
            age = None if sample is None else (t_ns - sample.t_ns) / 1e6
            return "hold_bus_lost", f"no exoskeleton sample for {'ever' if age is None else f'{age:.0f} ms'}", {
                "age_ms": age}
        if sample.hardware_errors:
            desc = "; ".join(f"id {i}: {describe_hardware_error(b) if b >= 0 else 'unreadable'}"
                             for i, b in sample.hardware_errors.items())
            return "hold_hardware_error", f"servo hardware error ({desc})", {"errors": dict(sample.hardware_errors)}
        if self.state == ENGAGED and self._last_target is not None:
            step = np.abs(self.target(sample, self._reference(q)) - self._last_target)
            if np.any(step > self.cfg.max_target_step_rad):
                j = int(np.argmax(step))
                return "hold_target_step", (f"target jumped {step[j]:.3f} rad on joint {j + 1} "
                                            f"(bound {self.cfg.max_target_step_rad} rad)"), {"step": step.tolist()}
        return None

    def _pair(self, target: np.ndarray, q: np.ndarray, t_ns: int) -> Command:
        delta = target - q
        if np.all(np.abs(delta) <= self.cfg.pair_tolerance_rad):
            self.state = ENGAGED
            self._last_target = None  # no feedforward from targets seen before engaging
            self._event(t_ns, "engaged", "exoskeleton and robot agree: teleoperation engaged",
                        {"deltas": delta.tolist()})
            return self._track(target, q, t_ns)
        too_far = np.abs(delta) > self.cfg.approach_max_delta_rad
        if self.cfg.pair_mode == "refuse" or np.any(too_far):
            if self.state != REFUSED:
                self.state = REFUSED
                self._approach_announced = False
                joints = ", ".join(f"j{j + 1} {d:+.3f}" for j, d in enumerate(delta)
                                   if abs(d) > self.cfg.pair_tolerance_rad)
                self._event(t_ns, "pairing_refused", f"exoskeleton and robot disagree (rad): {joints}; "
                            "move the exoskeleton to the robot's pose", {"deltas": delta.tolist()})
            return self._zero(t_ns, target, "pairing refused")
        if not self._approach_announced:
            self._approach_announced = True
            self._event(t_ns, "approaching", f"moving the robot toward the exoskeleton (max delta "
                        f"{np.max(np.abs(delta)):.3f} rad)", {"deltas": delta.tolist()})
        self.state = PAIRING
        speed = np.minimum(self.cfg.approach_speed_rad_s, self.vmax)
        v = np.clip(delta / self.dt, -speed, speed)  # never overshoot, never faster than approach speed
        return self._send(t_ns, v, target, q)

    def _track(self, target: np.ndarray, q: np.ndarray, t_ns: int) -> Command:
        v = self.cfg.kp * (target - q)
        if self.cfg.feedforward and self._last_target is not None:
            v = v + (target - self._last_target) / self.dt
        return self._send(t_ns, v, target, q)

    # -- helpers ---------------------------------------------------------------------------------------
    def _send(self, t_ns: int, v: np.ndarray, target: np.ndarray, q: np.ndarray) -> Command:
        """Clamp: stay inside the position limits over one tick, then inside the velocity limits."""
        v0 = v
        v = np.clip(v, (self.lo - q) / self.dt, (self.hi - q) / self.dt)
        v = np.clip(v, -self.vmax, self.vmax)
        return Command(t_ns, v, target, self.state, ~np.isclose(v, v0))

    def _zero(self, t_ns: int, target, reason: str) -> Command:
        return Command(t_ns, np.zeros(7), target, self.state, np.zeros(7, bool), reason)

    def _hold(self, t_ns: int, kind: str, message: str, data: dict) -> Command:
        if self.state != HOLD or self._hold_kind != kind:
            self._event(t_ns, kind, f"robot holds: {message}", data, level=logging.WARNING)
        self.state = HOLD
        self._hold_kind, self._hold_reason = kind, message
        self._last_target = None
        self._approach_announced = False
        return self._zero(t_ns, None, message)

    def _event(self, t_ns: int, kind: str, message: str, data: dict, level: int = logging.INFO) -> None:
        ev = TeleopEvent(t_ns, kind, message, data)
        self.events.append(ev)
        log.log(level, "teleop %s: %s", kind, message)
        if self.notify:
            self.notify(ev)
