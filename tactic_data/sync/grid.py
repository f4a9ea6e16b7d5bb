"""The 40 Hz grid of an episode and the per-stream sampling rules."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tactic_data.sync.report import StreamReport, stream_report

RULES = ("latest", "interpolate")


@dataclass
class StreamSyncConfig:
    rule: str = "latest"  # latest (sample at or before the tick) or interpolate (linear between neighbours)
    nominal_hz: float = 40.0  # the stream's native rate, for counting drops
    max_gap_ms: float = 100.0  # refuse the episode if two consecutive samples are further apart than this
    required: bool = True  # refuse episodes without this stream (else fill zeros and flag it in the report)


def _default_streams() -> dict[str, StreamSyncConfig]:
    return {
        "rgb": StreamSyncConfig("latest", 60.0, 100.0, True),
        "depth": StreamSyncConfig("latest", 60.0, 100.0, True),
        "joints": StreamSyncConfig("interpolate", 100.0, 100.0, True),
        # The skin boards' datagrams arrive on the wall clock: a host stall the recorder catches up (up to its
        # catch_up_ms, 250 ms) is a hole in this stream, since nothing arrives while the machine is stopped. The
        # bound matches that, so an episode the recorder kept whole is not refused for it; a longer stall
        # drops ticks and is refused here.
        "tactile": StreamSyncConfig("interpolate", 100.0, 250.0, False),
        # The leader's bus reader pauses ~0.3 s to ping every servo after a failed read; teleop holds the
        # robot meanwhile (the action stream stays on time), so such a pause is interpolated, not refused.
        "exo": StreamSyncConfig("interpolate", 250.0, 500.0, False),
        "action": StreamSyncConfig("latest", 40.0, 100.0, False),
    }


@dataclass
class SyncConfig:
    fps: int = 40  # dataset rate (the seed's 40 Hz logging stream)
    streams: dict[str, StreamSyncConfig] = field(default_factory=_default_streams)  # per-stream rules and bounds


class SyncRefused(RuntimeError):
    """An episode the builder will not turn into a dataset episode; ``reasons`` lists why."""

    def __init__(self, source: str, reasons: list[str], reports: dict[str, StreamReport] | None = None):
        self.source = source
        self.reasons = reasons
        self.reports = reports or {}
        super().__init__(f"{source}: refused: " + "; ".join(reasons))


@dataclass
class SyncResult:
    ticks_ns: np.ndarray  # (T,) int64, t0 + k * period
    picks: dict[str, np.ndarray]  # latest-rule streams: (T,) index of the sample used at each tick
    values: dict[str, np.ndarray]  # every vector stream resampled: (T, d)
    reports: dict[str, StreamReport]

    @property
    def t0_ns(self) -> int:
        return int(self.ticks_ns[0])


def tick_grid(starts: list[int], ends: list[int], fps: int) -> np.ndarray:
    """Ticks from the first instant every stream has a sample to the last instant all still have one."""
    period = 1_000_000_000 // fps
    if 1_000_000_000 % fps:
        raise ValueError(f"fps={fps} does not divide a second into whole nanoseconds")
    t0, t1 = max(starts), min(ends)
    if t1 < t0:
        return np.zeros(0, np.int64)
    return t0 + period * np.arange((t1 - t0) // period + 1, dtype=np.int64)


def latest_index(stamps: np.ndarray, ticks: np.ndarray) -> np.ndarray:
    """Index of the last sample at or before each tick (ticks must not precede the first sample)."""
    idx = np.searchsorted(stamps, ticks, side="right") - 1
    if np.any(idx < 0):
        raise ValueError("a tick precedes the stream's first sample")
    return idx


def interpolate(stamps: np.ndarray, values: np.ndarray, ticks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of (n, d) ``values`` at ``ticks``; also returns each tick's bracket width (ns)."""
    hi = np.clip(np.searchsorted(stamps, ticks, side="left"), 0, len(stamps) - 1)
    lo = np.where(stamps[hi] > ticks, np.maximum(hi - 1, 0), hi)
    span = (stamps[hi] - stamps[lo]).astype(np.float64)
    w = np.where(span > 0, (ticks - stamps[lo]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
    out = values[lo] * (1.0 - w) + values[hi] * w
    return out, stamps[hi] - stamps[lo]


def synchronise(stamps: dict[str, np.ndarray], vectors: dict[str, np.ndarray], cfg: SyncConfig,
                source: str = "episode", dims: dict[str, int] | None = None) -> SyncResult:
    """Resample streams onto the grid. ``stamps[role]`` (n,) sorted int64 ns; ``vectors[role]`` (n, d) for
    vector streams (image streams only have stamps). Missing optional streams are zero-filled with ``dims``.
    Raises :class:`SyncRefused` naming every problem."""
    reasons: list[str] = []
    for role, sc in cfg.streams.items():
        if sc.rule not in RULES:
            raise ValueError(f"sync rule of {role!r} must be one of {RULES}, got {sc.rule!r}")
        if sc.required and (role not in stamps or len(stamps[role]) == 0):
            reasons.append(f"missing stream '{role}'")
    if reasons:
        raise SyncRefused(source, reasons)
    present = [r for r in cfg.streams if r in stamps and len(stamps[r])]
    ticks = tick_grid([int(stamps[r][0]) for r in present], [int(stamps[r][-1]) for r in present], cfg.fps)
    if len(ticks) < 2:
        raise SyncRefused(source, ["streams do not overlap for two ticks "
                                   f"({', '.join(f'{r}: {len(stamps[r])} samples' for r in present)})"])
    window = (int(ticks[0]), int(ticks[-1]))
    picks, values, reports = {}, {}, {}
    for role, sc in cfg.streams.items():
        if role not in present:
            d = (dims or {}).get(role, 0)
            if role in vectors or d:
                values[role] = np.zeros((len(ticks), d))
            reports[role] = StreamReport(role, "missing", 0, sc.nominal_hz, 0.0, 0, 0.0, 0.0, 0.0, sc.max_gap_ms,
                                         True, "stream absent: zero-filled")
            continue
        st = stamps[role]
        if sc.rule == "latest" or role not in vectors:
            idx = latest_index(st, ticks)
            picks[role] = idx
            ages = ticks - st[idx]
            if role in vectors:
                values[role] = vectors[role][idx]
        else:
            values[role], ages = interpolate(st, vectors[role], ticks)
        reports[role] = stream_report(role, sc.rule, st, sc.nominal_hz, sc.max_gap_ms, window, ages)
    bad = [f"stream '{r}': {rep.problem}" for r, rep in reports.items() if not rep.ok]
    if bad:
        raise SyncRefused(source, bad, reports)
    return SyncResult(ticks, picks, values, reports)
