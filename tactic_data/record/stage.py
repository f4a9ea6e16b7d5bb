"""Record teleoperated episodes (the simulated operator by default) into raw MCAP sessions, then build."""

from __future__ import annotations

import logging
import os
import tempfile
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
              f"ticks {r.ticks['ticks']} (dropped {r.ticks['dropped_ticks']}, late {r.ticks['late_ticks']}, "
              f"max late {r.ticks['lateness_max_ms']} ms, teleop not engaged {r.ticks['teleop_not_engaged_ticks']})")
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
    """One long simulated episode through the full record loop (emulated exoskeleton, UDP skin, camera):
    ticks, dropped ticks, lateness and busy-time percentiles, real-time factor, stream rates and gaps."""
    import resource

    from tactic_data.bench import emit
    from tactic_data.raw import read_stamps
    from tactic_data.record.loop import Recorder
    from tactic_data.stall_probe import StallProbe
    from tactic_data.sim.config import CameraConfig
    from tactic_data.sim.env import task_config
    from tactic_data.skin.config import SkinConfig, SkinDriverConfig
    from tactic_data.sync import SyncConfig
    from tactic_data.sync.report import stream_report

    if cfg.seconds <= 0:
        raise ValueError(f"seconds must be > 0, got {cfg.seconds}")
    if cfg.cores:
        os.sched_setaffinity(0, set(sorted(os.sched_getaffinity(0))[: cfg.cores]))  # children inherit it
    with tempfile.TemporaryDirectory(dir=cfg.workdir or None) as tmp:
        rc = RecordConfig(task=task_config(cfg.task), camera=CameraConfig(width=cfg.width, height=cfg.height,
                                                                          fps=cfg.camera_fps, segmentation=False),
                          skin=SkinConfig(driver=SkinDriverConfig(
                              bind_port=0, realtime_priority=10 if cfg.realtime_priority else 0)), episodes=1, play=cfg.play,
                          seed=cfg.seed, episode_seconds=cfg.seconds, raw=str(Path(tmp) / "raw"),
                          build_after=False, skin_source=cfg.skin_source, trigger=cfg.trigger, progress=cfg.progress,
                          realtime_priority=cfg.realtime_priority, lock_memory=cfg.lock_memory,
                          catch_up_ms=cfg.catch_up_ms)
        rec = Recorder(rc)
        # The host's own stalls, seen by a separate process above the loop's priority: a late tick that falls
        # in one was the machine's, not the recorder's.
        probe = StallProbe(threshold_ms=5.0, priority=cfg.realtime_priority + 10 if cfg.realtime_priority else 0)
        try:
            with probe:
                res = rec.run()[0]
        finally:
            rec.close()
        usage = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        stamps = read_stamps(res.path)
        sync = SyncConfig()
        present = [r for r in sync.streams if len(stamps.get(r, ()))]
        window = (max(int(stamps[r][0]) for r in present), min(int(stamps[r][-1]) for r in present))
        streams = {}
        for role in present:
            sc = sync.streams[role]
            r = stream_report(role, sc.rule, stamps[role], sc.nominal_hz, sc.max_gap_ms, window, None)
            streams[role] = {"rate_hz": round(r.rate_hz, 2), "drops": r.drops,
                             "largest_gap_ms": round(r.largest_gap_ms, 2), "jitter_ms": round(r.jitter_ms, 3),
                             "within_bound": r.ok}
        raw_mb = Path(res.path).stat().st_size / 1e6
        n_msgs = sum(res.counts.values())
        figures = {"bench": "record", "task": cfg.task, "play": cfg.play, "skin": cfg.skin_source,
                   "camera": f"{cfg.width}x{cfg.height}@{cfg.camera_fps:g}", "cores": len(os.sched_getaffinity(0)),
                   "realtime_priority": cfg.realtime_priority, "lock_memory": cfg.lock_memory,
                   "episode_s": round(res.seconds, 2), "wall_s": round(res.wall_seconds, 2),
                   "realtime_factor": round(res.seconds / res.wall_seconds, 4) if res.wall_seconds else 0.0,
                   **res.ticks,
                   "ticks_per_s": round(res.ticks["ticks"] / res.wall_seconds, 2) if res.wall_seconds else 0.0,
                   "messages_per_s": round(n_msgs / res.wall_seconds, 1) if res.wall_seconds else 0.0,
                   "raw_mb": round(raw_mb, 2), "raw_mb_per_s": round(raw_mb / max(res.seconds, 1e-9), 2),
                   "cpu_s_recorder": round(usage[0].ru_utime + usage[0].ru_stime, 2),
                   "cpu_s_emulators": round(usage[1].ru_utime + usage[1].ru_stime - probe.cpu_s, 2),
                   "max_rss_mb": round(usage[0].ru_maxrss / 1024, 1),
                   "streams": streams, "messages": res.counts,
                   # late (caught-up) and dropped ticks that would have been on time without the stalls the probe
                   # saw in their lateness (the whole machine stopped)
                   **{f"{kind}_ticks_in_host_stalls": sum(probe.explains(at, late, rec.period_ns)
                                                          for at, late in ats)
                      for kind, ats in (("late", res.late_at), ("dropped", res.dropped_at))},
                   "catch_up_ms": cfg.catch_up_ms,
                   "host": probe.summary(10.0)}
    emit(figures)
    return 0


bench_main = bench
