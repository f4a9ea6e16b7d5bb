"""Benchmark: build throughput (real-time factor) with LeRobot's default encoders and the fast set, same run."""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from tactic_data.stage import QUIET, hydra_stage


@dataclass
class BuildBenchConfig:
    episodes: int = 2  # synthetic sessions to build
    seconds: float = 15.0  # length of each session
    width: int = 320  # camera width
    height: int = 240  # camera height
    encoders: list[str] = field(default_factory=lambda: ["lerobot", "fast"])  # conf/build_encoder presets to time
    cores: int = 2  # CPU cores the build may use (sched_setaffinity; 0 = all)
    workdir: str = ""  # where to write sessions and datasets ("" = a temporary directory)


@hydra_stage("build", BuildBenchConfig, hydra_overrides=QUIET)
def run(cfg: BuildBenchConfig) -> int:
    from tactic_data.bench import emit
    from tactic_data.dataset.build import BuildConfig, build
    from tactic_data.dataset.encoders import encoder_preset
    from tactic_data.raw.synthetic import SyntheticStreams, write_synthetic_session

    if cfg.cores:
        os.sched_setaffinity(0, set(sorted(os.sched_getaffinity(0))[: cfg.cores]))
    with tempfile.TemporaryDirectory(dir=cfg.workdir or None) as tmp:
        raw = Path(tmp) / "raw"
        t0 = time.perf_counter()
        for i in range(cfg.episodes):
            write_synthetic_session(raw / f"episode_{i:06d}.mcap",
                                    SyntheticStreams(seconds=cfg.seconds, width=cfg.width, height=cfg.height, seed=i))
        t_raw = time.perf_counter() - t0
        figures = {"bench": "build", "episodes": cfg.episodes, "episode_seconds": cfg.seconds,
                   "width": cfg.width, "height": cfg.height, "cores": len(os.sched_getaffinity(0)),
                   "raw_mb": round(sum(p.stat().st_size for p in raw.iterdir()) / 1e6, 2),
                   "synthetic_write_s": round(t_raw, 2)}
        # Untimed warm-up: the first build in a process imports LeRobot's stack (torch, torchvision, datasets:
        # several seconds), which would otherwise be charged to whichever preset runs first.
        warm = Path(tmp) / "warm"
        write_synthetic_session(warm / "episode_000000.mcap",
                                SyntheticStreams(seconds=1.0, width=cfg.width, height=cfg.height, seed=99))
        for name in cfg.encoders:
            build(BuildConfig(raw=str(warm), repo_id=f"warm/{name}", root=str(Path(tmp) / f"warm_{name}"),
                              progress=False, encoder=encoder_preset(name)))
        for name in cfg.encoders:
            enc = encoder_preset(name)
            cpu0, main0 = time.process_time(), time.thread_time()
            s = build(BuildConfig(raw=str(raw), repo_id=f"bench/{name}", root=str(Path(tmp) / name), progress=False,
                                  encoder=enc))
            cpu, main = time.process_time() - cpu0, time.thread_time() - main0
            # CPU seconds are what the build costs whatever else runs: on an otherwise idle machine its wall time is
            # at least max(main thread, all threads / cores), so this bounds the real-time factor from above.
            figures[f"{name}_cpu_s"] = round(cpu, 2)
            figures[f"{name}_main_thread_cpu_s"] = round(main, 2)
            cores = len(os.sched_getaffinity(0))
            figures[f"{name}_cpu_bound_realtime_factor"] = round(s.episode_seconds / max(main, cpu / cores, 1e-9), 2)
            figures[f"{name}_seconds"] = round(s.seconds, 2)
            figures[f"{name}_realtime_factor"] = round(s.realtime_factor, 2)
            figures[f"{name}_frames_per_s"] = round(s.frames / s.seconds, 1)
            figures[f"{name}_dataset_mb"] = round(sum(p.stat().st_size for p in (Path(tmp) / name).rglob("*")
                                                      if p.is_file()) / 1e6, 2)
        if "lerobot" in cfg.encoders and "fast" in cfg.encoders:
            figures["fast_over_lerobot"] = round(figures["fast_realtime_factor"] / figures["lerobot_realtime_factor"], 2)
    emit(figures)
    return 0


main = run
