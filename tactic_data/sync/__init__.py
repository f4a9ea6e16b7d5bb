"""40 Hz synchronisation of a raw session's streams (DESIGN.md §6) and its per-stream report.

For each tick of the episode's grid (t0 + k · 25 ms): images take the latest sample at or before the tick;
joints and forces are interpolated between the samples around it (or the latest, per stream config);
commands hold the latest. Each stream gets a report (rate, drops, largest gap, jitter, age at the ticks),
and an episode whose stream has a gap beyond its bound is refused with the reason.
"""

from tactic_data.sync.grid import SyncRefused, SyncResult, StreamSyncConfig, SyncConfig, synchronise, tick_grid
from tactic_data.sync.report import StreamReport, stream_report

__all__ = [
    "StreamReport",
    "StreamSyncConfig",
    "SyncConfig",
    "SyncRefused",
    "SyncResult",
    "stream_report",
    "synchronise",
    "tick_grid",
]
