"""Print the Gen3 + skin model (joints, limits, taxels) and draw it in rerun at a configuration."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from tactic_data.stage import hydra_stage

log = logging.getLogger(__name__)


@dataclass
class RobotInfoConfig:
    q: list[float] = field(default_factory=lambda: [0.0] * 7)  # configuration to draw, rad (7 values)
    rrd: str = "robot_info.rrd"  # rerun recording to write ("" for none)
    urdf_out: str = ""  # also copy the generated URDF here ("" for no copy)


def describe() -> str:
    from tactic_data.robot import TAXELS, gen3, gen3_urdf_path

    lower, upper = gen3.position_limits(soft_continuous=False)
    lines = [f"Kinova Gen3 7-DoF + 22-pad skin  (URDF: {gen3_urdf_path()})", "", "joints:"]
    for j, name in enumerate(gen3.JOINT_NAMES):
        pos = "continuous (soft ±2π)" if gen3.CONTINUOUS[j] else f"[{lower[j]:+.2f}, {upper[j]:+.2f}] rad"
        lines.append(f"  {name}  {pos:<24} vel ±{gen3.VELOCITY_LIMIT[j]:.4f} rad/s  effort {gen3.EFFORT_LIMIT[j]:.0f} N·m"
                     f"  → {gen3.LINK_NAMES[j + 1]}")
    lines += ["", "taxels (index = column of observation.tactile):"]
    for t in TAXELS:
        p, n = np.round(t.position, 4), np.round(t.normal, 3)
        lines.append(f"  {t.index:2d} {t.name:<18} {t.mount:<10} {t.link:<24} pos {p.tolist()}  normal {n.tolist()}")
    return "\n".join(lines)


@hydra_stage("robot-info", RobotInfoConfig, config_name="robot_info")
def run(cfg: RobotInfoConfig) -> int:
    import shutil

    from tactic_data.robot import Kinematics, gen3_urdf_path

    if len(cfg.q) != 7:
        raise ValueError(f"q must have 7 values, got {len(cfg.q)}")
    print(describe())
    kin = Kinematics().compute(np.asarray(cfg.q, dtype=float))
    tool = kin.tool_pose
    print(f"\ntool_frame at q={list(cfg.q)}: position {np.round(tool[:3, 3], 4).tolist()} m")
    if cfg.urdf_out:
        shutil.copy(gen3_urdf_path(), cfg.urdf_out)
        print(f"URDF copied to {cfg.urdf_out}")
    if cfg.rrd:
        from tactic_data.viz import log_arm, open_recording

        rec = open_recording(cfg.rrd, "tactic_robot_info")
        log_arm(rec, kin)
        rec.flush()
        print(f"rerun recording written to {cfg.rrd}")
    return 0


main = run
