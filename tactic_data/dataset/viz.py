"""``tactic dataset viz``: one episode as a rerun recording (images, depth, forces, joints, actions, arm)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from tactic_data.dataset import features as F


def episode_to_rrd(root: str | Path, episode: int, rrd: str | Path, repo_id: str = "", every: int = 1,
                   arm: bool = True, progress: bool = True) -> Path:
    """Write episode ``episode`` of the dataset at ``root`` to ``rrd`` on the ``time`` (s) and ``frame`` timelines."""
    import rerun as rr

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from tactic_data.viz import log_arm, open_recording

    root = Path(root)
    ds = LeRobotDataset(repo_id or root.name, root=root, episodes=[episode])
    if episode >= ds.meta.total_episodes or episode < 0:
        raise ValueError(f"{root}: episode {episode} out of range (dataset has {ds.meta.total_episodes})")
    kin = None
    if arm:
        from tactic_data.robot import Kinematics

        kin = Kinematics()
    rec = open_recording(rrd, f"tactic_dataset_{root.name}_ep{episode}")
    for i in tqdm(range(0, len(ds), max(every, 1)), desc=f"viz episode {episode}", unit="frame", disable=not progress):
        item = ds[i]  # indices of a dataset opened on one episode run over that episode's frames
        rec.set_time("frame", sequence=int(item["frame_index"]))
        rec.set_time("time", duration=float(item["timestamp"]))
        rgb = (item[F.RGB].numpy().transpose(1, 2, 0) * 255).clip(0, 255).astype(np.uint8)
        rec.log("camera/rgb", rr.Image(rgb))
        rec.log("camera/depth", rr.DepthImage(item[F.DEPTH].numpy()[0], meter=1000.0))
        forces = item[F.TACTILE].numpy()
        for name, key in (("joints/q", F.STATE), ("joints/dq", F.VELOCITY), ("action", F.ACTION), ("exo", F.EXO)):
            v = item[key].numpy()
            for j, jn in enumerate(F.JOINT_NAMES):
                rec.log(f"{name}/{jn}", rr.Scalars(float(v[j])))
        for k, pad in enumerate(F.PAD_NAMES):
            rec.log(f"tactile/{pad}", rr.Scalars(float(forces[k])))
        rec.log("tactile/bars", rr.BarChart(forces))
        if kin is not None:
            log_arm(rec, kin.compute(item[F.STATE].numpy().astype(float)), forces)
    rec.flush()
    return Path(rrd)
