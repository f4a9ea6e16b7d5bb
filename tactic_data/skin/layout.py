"""Which board carries which pads: one Feather M0 per mount, board id = mount index (tactic_data.robot.skin)."""

from __future__ import annotations

from dataclasses import dataclass

from tactic_data.robot.skin import MOUNTS, TAXELS

N_PADS = len(TAXELS)


@dataclass(frozen=True)
class Board:
    board_id: int
    mount: str
    pads: tuple[int, ...]  # indices into observation.tactile, in the board's channel order

    @property
    def channels(self) -> int:
        return len(self.pads)


def boards() -> tuple[Board, ...]:
    out = []
    for k, mount in enumerate(MOUNTS):
        pads = tuple(t.index for t in TAXELS if t.mount == mount.name)
        out.append(Board(k, mount.name, pads))
    assert sorted(p for b in out for p in b.pads) == list(range(N_PADS))
    return tuple(out)


BOARDS = boards()
