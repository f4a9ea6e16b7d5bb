"""Rerun drawing helpers shared by every stage that writes an ``.rrd``."""

from tactic_data.viz.arm import force_colors, log_arm, open_recording

__all__ = ["force_colors", "log_arm", "open_recording"]
