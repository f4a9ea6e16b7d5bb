"""`tactic viz`: the top-level stage draws a dataset episode, with the options of `tactic dataset viz`."""

from __future__ import annotations

import subprocess
import sys

TACTIC = [sys.executable, "-m", "tactic_data.cli"]


def test_tactic_viz_writes_the_episode_rrd(built, tmp_path):
    from rerun.chunk import RrdReader

    _, root, _ = built
    rrd = tmp_path / "ep0.rrd"
    out = subprocess.run([*TACTIC, "viz", f"root={root}", "episode=0", "every=20", f"rrd={rrd}", "progress=false"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "/camera/depth" in set(RrdReader(rrd).store().schema().entity_paths())


def test_tactic_viz_names_a_mistyped_key(built):
    _, root, _ = built
    out = subprocess.run([*TACTIC, "viz", f"root={root}", "episod=0"], capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    assert "episod" in out.stderr
