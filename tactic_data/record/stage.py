"""Record teleoperated episodes (the simulated operator by default) into raw MCAP sessions, then build."""

from __future__ import annotations

import json
import logging
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from tactic_data.record.config import RecordBenchConfig, RecordConfig
from tactic_data.stage import QUIET, hydra_stage

log = logging.getLogger(__name__)


def record(cfg: RecordConfig):
    from tactic_data.record.loop import Recorder

    rec = Recorder(cfg)
    try:
        return rec.run()
    finally:
        rec.close()


@hydra_stage("record", RecordConfig, config_name="record")
def run(cfg: RecordConfig) -> int:
    results = record(cfg)
    for r in results:
        print(f"recorded {r.path}: {r.task} {r.play} seed {r.seed}, {r.seconds:.1f} s, success={r.success}, "
              f"ticks {r.ticks['ticks']} (dropped {r.ticks['dropped_ticks']}, max late {r.ticks['lateness_max_ms']} ms)")
    if cfg.build_after:
        from tactic_data.dataset.build import build

        s = build(replace(cfg.build, raw=cfg.raw, repo_id=cfg.repo_id, progress=cfg.progress))
        print(f"dataset {s.root}: built {len(s.built)} new episode(s), {s.frames} frames; "
              f"{len(s.skipped)} already built; {len(s.refused)} refused")
        for r in s.refused:
            print(f"  refused {r['raw']}: {'; '.join(r['reasons'])}")
    return 0


main = run


@hydra_stage("record", RecordBenchConfig, hydra_overrides=QUIET)
def bench(cfg: RecordBenchConfig) -> int:
    """One long simulated episode through the full record loop; prints ticks, drops and stream rates."""
    from tactic_data.bench import emit
    from tactic_data.raw import read_session
    from tactic_data.record.loop import Recorder
    from tactic_data.sim.config import CameraConfig
    from tactic_data.skin.config import SkinConfig, SkinDriverConfig
    from tactic_data.sim.env import task_config
    from tactic_data.sync import SyncConfig, synchronise  # noqa: F401
    from tactic_data.dataset.frames import synchronise_session

    with tempfile.TemporaryDirectory(dir=cfg.workdir or None) as tmp:
        rc = RecordConfig(task=task_config(cfg.task), camera=CameraConfig(width=cfg.width, height=cfg.height,
                                                                          fps=cfg.camera_fps, segmentation=False),
                          skin=SkinConfig(driver=SkinDriverConfig(bind_port=0)), episodes=1, play=cfg.play,
                          seed=cfg.seed, episode_seconds=cfg.seconds, raw=str(Path(tmp) / "raw"),
                          build_after=False, skin_source=cfg.skin_source, progress=False)
        t0, cpu0 = time.perf_counter(), time.process_time()
        rec = Recorder(rc)
        try:
            res = rec.run()[0]
        finally:
            rec.close()
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        session = read_session(res.path)
        frames = synchronise_session(session, SyncConfig(), None)
        streams = {k: {"rate_hz": round(r.rate_hz, 2), "drops": r.drops, "largest_gap_ms": round(r.largest_gap_ms, 2),
                       "jitter_ms": round(r.jitter_ms, 3)} for k, r in frames.sync.reports.items()}
        figures = {"bench": "record", "task": cfg.task, "play": cfg.play, "skin": cfg.skin_source,
                   "episode_s": round(res.seconds, 2), "wall_s": round(wall, 2),
                   "realtime_factor": round(res.seconds / wall, 3), "cpu_cores_used": round(cpu / wall, 2),
                   "cpu_count": os.cpu_count(), **res.ticks, "frames_40hz": len(frames), "streams": streams,
                   "raw_mb": round(Path(res.path).stat().st_size / 1e6, 2), "messages": res.counts}
    emit(figures)
    return 0


bench_main = bench
_ = json
