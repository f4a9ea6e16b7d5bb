"""Exoskeleton -> Gen3 joint mapping: per joint ``q = direction * scale * wrap(theta - offset)``.

The exoskeleton is a scaled kinematic replica, so each joint maps linearly; the zero offset comes from
reading the servos while the exoskeleton is held at a known posture (``tactic exo-calibrate``), the
direction and scale from the build. The file is JSON; :meth:`ExoCalibration.load` validates it.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

FORMAT_VERSION = 1
N_JOINTS = 7


class CalibrationError(ValueError):
    """A calibration file or value that cannot be used (the message names the field)."""


def wrap_angle(a):
    """Wrap to [-pi, pi) so a servo crossing its 0/4095 tick does not jump by 2*pi."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class JointCalibration:
    offset_rad: float  # servo angle (rad) at which the robot joint is at 0
    direction: int  # +1 or -1
    scale: float  # robot rad per exoskeleton rad


@dataclass
class ExoCalibration:
    joints: list[JointCalibration]
    trigger_zero_rad: float = 0.0  # trigger servo angle with the handle released
    posture: list[float] = field(default_factory=lambda: [0.0] * N_JOINTS)  # robot angles it was taken at
    created: str = ""  # ISO time of the calibration
    version: int = FORMAT_VERSION

    # -- construction ----------------------------------------------------------------------------------
    @classmethod
    def from_posture(cls, exo_angles: Sequence[float], trigger_angle: float, posture: Sequence[float],
                     directions: Sequence[int], scales: Sequence[float]) -> "ExoCalibration":
        """Offsets such that the measured exoskeleton angles map exactly onto ``posture``."""
        theta = _vector(exo_angles, "exo_angles")
        q = _vector(posture, "posture")
        d = [_direction(v, j) for j, v in enumerate(directions)]
        s = [_scale(v, j) for j, v in enumerate(scales)]
        if len(d) != N_JOINTS or len(s) != N_JOINTS:
            raise CalibrationError(f"directions and scales need {N_JOINTS} values each")
        joints = [JointCalibration(float(wrap_angle(theta[j] - q[j] / (d[j] * s[j]))), d[j], s[j])
                  for j in range(N_JOINTS)]
        now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        return cls(joints, float(trigger_angle), q.tolist(), now)

    # -- mapping ----------------------------------------------------------------------------------------
    def to_robot(self, exo_angles) -> np.ndarray:
        """(..., 7) exoskeleton servo angles -> (..., 7) robot joint angles, rad."""
        theta = np.asarray(exo_angles, dtype=float)
        off = np.array([j.offset_rad for j in self.joints])
        gain = np.array([j.direction * j.scale for j in self.joints])
        return gain * wrap_angle(theta - off)

    def to_exo(self, q) -> np.ndarray:
        """Inverse of :meth:`to_robot` (used by the simulated operator to drive the emulator)."""
        off = np.array([j.offset_rad for j in self.joints])
        gain = np.array([j.direction * j.scale for j in self.joints])
        return wrap_angle(np.asarray(q, dtype=float) / gain + off)

    # -- files ------------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> "ExoCalibration":
        path = Path(path)
        try:
            raw = json.loads(path.read_text())
        except FileNotFoundError:
            raise CalibrationError(f"{path}: no calibration file (run `tactic exo-calibrate`)") from None
        except json.JSONDecodeError as exc:
            raise CalibrationError(f"{path}: not JSON ({exc})") from None
        return cls.from_dict(raw, str(path))

    @classmethod
    def from_dict(cls, raw: dict, where: str = "calibration") -> "ExoCalibration":
        if not isinstance(raw, dict):
            raise CalibrationError(f"{where}: expected an object")
        if raw.get("version") != FORMAT_VERSION:
            raise CalibrationError(f"{where}: version {raw.get('version')!r}, this code reads {FORMAT_VERSION}")
        joints = raw.get("joints")
        if not isinstance(joints, list) or len(joints) != N_JOINTS:
            raise CalibrationError(f"{where}: 'joints' must be a list of {N_JOINTS} entries")
        parsed = []
        for j, entry in enumerate(joints):
            if not isinstance(entry, dict) or set(entry) != {"offset_rad", "direction", "scale"}:
                raise CalibrationError(f"{where}: joints[{j}] must have exactly offset_rad, direction, scale")
            off = entry["offset_rad"]
            if not isinstance(off, (int, float)) or not math.isfinite(off) or abs(off) > math.pi + 1e-9:
                raise CalibrationError(f"{where}: joints[{j}].offset_rad must be finite in [-pi, pi], got {off!r}")
            parsed.append(JointCalibration(float(off), _direction(entry["direction"], j), _scale(entry["scale"], j)))
        trig = raw.get("trigger_zero_rad", 0.0)
        if not isinstance(trig, (int, float)) or not math.isfinite(trig):
            raise CalibrationError(f"{where}: trigger_zero_rad must be finite, got {trig!r}")
        posture = _vector(raw.get("posture", [0.0] * N_JOINTS), f"{where}: posture").tolist()
        return cls(parsed, float(trig), posture, str(raw.get("created", "")))


def _vector(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (N_JOINTS,) or not np.all(np.isfinite(a)):
        raise CalibrationError(f"{what} must be {N_JOINTS} finite numbers, got {v!r}")
    return a


def _direction(v, j: int) -> int:
    if v not in (1, -1) or isinstance(v, bool):
        raise CalibrationError(f"joints[{j}].direction must be +1 or -1, got {v!r}")
    return int(v)


def _scale(v, j: int) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise CalibrationError(f"joints[{j}].scale must be a finite number > 0, got {v!r}")
    return float(v)
