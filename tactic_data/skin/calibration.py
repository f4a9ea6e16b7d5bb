"""Per-channel linear calibration of the skin: ``force_N = gain * raw + intercept``, fitted by least squares.

The seed presses each pad against an ATI Nano25 at several loads; each (filtered raw reading, reference
force) pair is one row of the fit. Files are JSON. At runtime a tare replaces the intercept by the
measured no-contact offset: ``force = gain * (raw - tare_raw)``.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactic_data.skin.layout import N_PADS

FORMAT_VERSION = 1


class SkinCalibrationError(ValueError):
    pass


@dataclass
class SkinCalibration:
    gain: np.ndarray  # (22,) N per ADC count
    intercept: np.ndarray  # (22,) N at raw = 0
    rms_n: np.ndarray = field(default_factory=lambda: np.full(N_PADS, np.nan))  # (22,) fit residual RMS, N
    r2: np.ndarray = field(default_factory=lambda: np.full(N_PADS, np.nan))  # (22,) coefficient of determination
    pairs: np.ndarray = field(default_factory=lambda: np.zeros(N_PADS, int))  # (22,) pairs used per channel
    created: str = ""

    def __post_init__(self):
        for name in ("gain", "intercept", "rms_n", "r2", "pairs"):
            a = np.asarray(getattr(self, name), dtype=float if name != "pairs" else int)
            if a.shape != (N_PADS,):
                raise SkinCalibrationError(f"{name} must have {N_PADS} values, got shape {a.shape}")
            setattr(self, name, a)
        if not np.all(np.isfinite(self.gain)) or np.any(self.gain <= 0):
            bad = np.flatnonzero(~np.isfinite(self.gain) | (self.gain <= 0)).tolist()
            raise SkinCalibrationError(f"gain must be finite and > 0 on every channel (bad channels {bad})")
        if not np.all(np.isfinite(self.intercept)):
            raise SkinCalibrationError("intercept must be finite on every channel")

    def force(self, raw) -> np.ndarray:
        return self.gain * np.asarray(raw, dtype=float) + self.intercept

    def raw(self, force) -> np.ndarray:
        """Inverse (what the emulator sends for a force)."""
        return (np.asarray(force, dtype=float) - self.intercept) / self.gain

    # -- fitting -----------------------------------------------------------------------------------------
    @classmethod
    def fit(cls, channel: np.ndarray, raw: np.ndarray, force: np.ndarray, min_pairs: int = 3,
            min_r2: float = 0.98) -> "SkinCalibration":
        """Least squares per channel over (channel, raw, force) rows; every channel needs ``min_pairs``."""
        channel = np.asarray(channel, dtype=int)
        raw, force = np.asarray(raw, dtype=float), np.asarray(force, dtype=float)
        if not (channel.shape == raw.shape == force.shape) or channel.ndim != 1:
            raise SkinCalibrationError("channel, raw and force must be 1-D arrays of one length")
        if np.any((channel < 0) | (channel >= N_PADS)) or not np.all(np.isfinite(raw) & np.isfinite(force)):
            raise SkinCalibrationError(f"channels must be 0..{N_PADS - 1} and values finite")
        gain, icpt, rms, r2, n = (np.zeros(N_PADS) for _ in range(5))
        problems = []
        for c in range(N_PADS):
            m = channel == c
            n[c] = m.sum()
            if n[c] < min_pairs or np.ptp(raw[m]) == 0:
                problems.append(f"channel {c}: {int(n[c])} pairs / no raw spread")
                continue
            A = np.column_stack([raw[m], np.ones(int(n[c]))])
            (gain[c], icpt[c]), *_ = np.linalg.lstsq(A, force[m], rcond=None)
            resid = force[m] - A @ np.array([gain[c], icpt[c]])
            rms[c] = np.sqrt(np.mean(resid ** 2))
            ss = np.sum((force[m] - force[m].mean()) ** 2)
            r2[c] = 1.0 - np.sum(resid ** 2) / ss if ss > 0 else 0.0
            if r2[c] < min_r2 or gain[c] <= 0:
                problems.append(f"channel {c}: poor fit (R^2 {r2[c]:.4f}, gain {gain[c]:.4g})")
        if problems:
            raise SkinCalibrationError("calibration fit refused: " + "; ".join(problems))
        now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        return cls(gain, icpt, rms, r2, n.astype(int), now)

    # -- files ---------------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        doc = {"version": FORMAT_VERSION, "created": self.created, "unit": "N = gain * raw + intercept",
               "gain": self.gain.tolist(), "intercept": self.intercept.tolist(), "rms_n": self.rms_n.tolist(),
               "r2": self.r2.tolist(), "pairs": self.pairs.tolist()}
        path.write_text(json.dumps(doc, indent=1) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> "SkinCalibration":
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except FileNotFoundError:
            raise SkinCalibrationError(f"{path}: no skin calibration (run `tactic skin-calibrate`)") from None
        except json.JSONDecodeError as exc:
            raise SkinCalibrationError(f"{path}: not JSON ({exc})") from None
        if not isinstance(doc, dict) or doc.get("version") != FORMAT_VERSION:
            raise SkinCalibrationError(f"{path}: expected a version-{FORMAT_VERSION} skin calibration")
        try:
            return cls(np.array(doc["gain"], float), np.array(doc["intercept"], float),
                       np.array(doc.get("rms_n", [np.nan] * N_PADS), float),
                       np.array(doc.get("r2", [np.nan] * N_PADS), float),
                       np.array(doc.get("pairs", [0] * N_PADS), int), str(doc.get("created", "")))
        except KeyError as exc:
            raise SkinCalibrationError(f"{path}: missing field {exc}") from None
        except (TypeError, ValueError) as exc:
            raise SkinCalibrationError(f"{path}: {exc}") from None


def read_pairs(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSV with a header ``channel,raw,force_n`` (one reference reading per row)."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or not {"channel", "raw", "force_n"} <= set(reader.fieldnames):
            raise SkinCalibrationError(f"{path}: needs columns channel,raw,force_n (got {reader.fieldnames})")
        rows = [(int(r["channel"]), float(r["raw"]), float(r["force_n"])) for r in reader]
    if not rows:
        raise SkinCalibrationError(f"{path}: no rows")
    a = np.array(rows)
    return a[:, 0].astype(int), a[:, 1], a[:, 2]


def write_pairs(path: str | Path, channel, raw, force) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["channel", "raw", "force_n"])
        for c, r, y in zip(channel, raw, force):
            w.writerow([int(c), f"{r:.4f}", f"{y:.5f}"])
    return path
