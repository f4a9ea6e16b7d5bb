"""The figures of docs/sim.md: per task, the camera's RGB, depth and segmentation at the start of a seeded
expert episode and at its end (``python -m tactic_data.sim.figures [out_dir] [seed]``)."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from tactic_data.sim import SEGMENTATION_CLASSES, TacticEnv, make_expert, run_episode

TASKS = ("maze", "side_rollover", "limb_repositioning")
#: class id -> BGR colour
PALETTE = {"background": (40, 40, 40), "robot": (60, 180, 255), "obstacle": (200, 120, 60), "manikin": (90, 200, 90)}


def _panel(frame) -> np.ndarray:
    rgb = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR)
    d = frame.depth.astype(np.float32)
    valid = d > 0
    lo, hi = (np.percentile(d[valid], [1, 99]) if valid.any() else (0.0, 1.0))
    scaled = np.clip((d - lo) / max(hi - lo, 1.0), 0, 1)
    depth = cv2.applyColorMap((255 * (1 - scaled)).astype(np.uint8), cv2.COLORMAP_TURBO)
    depth[~valid] = 0
    seg = np.zeros_like(rgb)
    for name, cid in SEGMENTATION_CLASSES.items():
        seg[frame.segmentation == cid] = PALETTE[name]
    return np.hstack([rgb, depth, seg])


def task_figure(task: str, seed: int = 0) -> tuple[np.ndarray, dict]:
    env = TacticEnv(task)
    try:
        obs, _ = env.reset(seed=seed)
        start = _panel(env.render_camera(segmentation=True))
        summary = run_episode(env, make_expert(env), obs)
        end = _panel(env.render_camera(segmentation=True))
    finally:
        env.close()
    img = np.vstack([start, end])
    for row, label in ((0, "start"), (1, f"expert end ({summary['seconds']:.1f} s, success={summary['success']})")):
        cv2.putText(img, f"{task} seed {seed}: {label}", (6, 18 + row * start.shape[0]), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return img, summary


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "docs/figures")
    seed = int(argv[1]) if len(argv) > 1 else 0
    out.mkdir(parents=True, exist_ok=True)
    for task in TASKS:
        img, summary = task_figure(task, seed)
        path = out / f"sim_{task}.png"
        cv2.imwrite(str(path), img)
        print(path, summary["success"], round(summary["seconds"], 2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
