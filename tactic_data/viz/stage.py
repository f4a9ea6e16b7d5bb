"""Draw a dataset episode in rerun (images, depth, forces, joints, actions): `tactic viz repo_id=... episode=0`."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """`tactic viz [overrides]` is `tactic dataset viz [overrides]`: one .rrd per call (`rrd=...`)."""
    from tactic_data.dataset.cli import main as dataset_main

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-h", "--help"):
        print(f"usage: tactic viz [overrides]\n\n{__doc__}\n\nSame options as `tactic dataset viz`: "
              "repo_id, root, episode, every, rrd (see `tactic dataset viz --help`).")
        return 0
    return dataset_main(["viz", *argv])
