"""Episode metadata kept in each raw session (MCAP Metadata records) and carried into the dataset."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

PLAYS = ("expert", "random")
METADATA_START = "tactic.episode"  # written when the episode starts (success unknown)
METADATA_END = "tactic.episode_end"  # written when it ends: success, notes, duration; absent if interrupted


@dataclass
class EpisodeInfo:
    task: str  # task name (e.g. 3d_maze); also the LeRobot task string
    play: str = "expert"  # expert or random play
    operator: str = ""  # who (or which simulated operator) teleoperated
    notes: str = ""  # free text
    success: bool | None = None  # task success, None while unknown
    source: str = "sim"  # sim, hardware or ros2bag
    seed: int | None = None  # scene seed (simulation)
    extra: dict[str, str] = field(default_factory=dict)  # anything else (robot serial, scene id ...)

    def __post_init__(self) -> None:
        if self.play not in PLAYS:
            raise ValueError(f"episode play must be one of {PLAYS}, got {self.play!r}")
        if not self.task:
            raise ValueError("episode task must be a non-empty name")

    def to_metadata(self) -> dict[str, str]:
        """MCAP metadata is a str -> str map: scalars as text, the rest as JSON."""
        out = {}
        for k, v in asdict(self).items():
            out[k] = v if isinstance(v, str) else json.dumps(v)
        return out

    @classmethod
    def from_metadata(cls, start: dict[str, str], end: dict[str, str] | None = None) -> "EpisodeInfo":
        merged = {**start, **(end or {})}
        kw = {}
        for k in ("task", "play", "operator", "notes", "source"):
            if k in merged:
                kw[k] = merged[k]
        for k in ("success", "seed", "extra"):
            if k in merged:
                kw[k] = json.loads(merged[k])
        return cls(**kw)
