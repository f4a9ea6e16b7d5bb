"""Build the 40 Hz LeRobot dataset from raw MCAP sessions (ours or a ROS 2 bag), incrementally."""

from __future__ import annotations

import gc
import logging
import shutil
import time
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from tactic_data.dataset import features as F
from tactic_data.dataset import sidecar
from tactic_data.dataset.atomic import atomic_parquet_files, remove_partial_files
from tactic_data.dataset.encoders import (EncoderConfig, image_stats, lerobot_encoders, quiet_codecs,
                                         skip_noop_image_embedding)
from tactic_data.dataset.episode_index import lean_episode_index
from tactic_data.dataset.frames import TRUNCATED, load_session_frames
from tactic_data.raw import RawSessionError, TopicMap, list_sessions
from tactic_data.stage import hydra_stage
from tactic_data.sync import SyncConfig, SyncRefused

log = logging.getLogger(__name__)


@dataclass
class BuildConfig:
    raw: str = "datasets/raw/tactic_sim"  # raw session directory (episode_*.mcap), a ROS 2 bag directory, or one .mcap
    repo_id: str = "local/tactic_sim"  # LeRobot repo id of the dataset
    root: str = ""  # dataset root ("" = datasets/<repo_id>)
    width: int = 0  # image width of the dataset (0 = the camera's)
    height: int = 0  # image height of the dataset (0 = the camera's)
    truncated: str = "skip"  # interrupted sessions (no footer): skip, recover (use the readable part), fail
    default_task: str = "3d_maze"  # task of sessions without episode metadata (a foreign ROS 2 bag)
    default_play: str = "expert"  # expert/random for sessions without episode metadata
    max_episodes: int = 0  # build at most this many new episodes (0 = all)
    fail_on_refusal: bool = False  # exit non-zero if any episode was refused
    progress: bool = True  # tqdm bars
    topics: TopicMap = field(default_factory=TopicMap)  # topic map (config group topics/)
    sync: SyncConfig = field(default_factory=SyncConfig)  # 40 Hz rules and gap bounds
    encoder: EncoderConfig = field(default_factory=EncoderConfig)  # video encoders (config group build_encoder: build_encoder@encoder=lerobot)


def dataset_root(repo_id: str, root: str = "") -> Path:
    return Path(root) if root else Path("datasets") / repo_id


@dataclass
class BuildSummary:
    root: str
    built: list[dict]
    skipped: list[str]
    refused: list[dict]
    frames: int
    seconds: float
    episode_seconds: float  # duration of the built episodes (real time)

    @property
    def realtime_factor(self) -> float:
        return self.episode_seconds / self.seconds if self.seconds > 0 else 0.0


def _open_dataset(cfg: BuildConfig, root: Path, size: tuple[int, int]):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    rgb_enc, depth_enc = lerobot_encoders(cfg.encoder)
    kw = dict(rgb_encoder=rgb_enc, depth_encoder=depth_enc, streaming_encoding=cfg.encoder.streaming,
              encoder_threads=cfg.encoder.threads or None, encoder_queue_maxsize=100_000)
    if (root / "meta" / "info.json").is_file():
        ds = LeRobotDataset.resume(cfg.repo_id, root=root, **kw)
        want = F.dataset_features(*size)
        have = ds.meta.features
        for key in (F.RGB, F.DEPTH):
            if tuple(have[key]["shape"]) != tuple(want[key]["shape"]):
                raise ValueError(f"{root}: dataset images are {tuple(have[key]['shape'])} but this build makes "
                                 f"{tuple(want[key]['shape'])}; set width/height to match or use a new repo_id")
        return ds
    root.parent.mkdir(parents=True, exist_ok=True)
    return LeRobotDataset.create(cfg.repo_id, F.FPS, F.dataset_features(*size), root=root, robot_type=F.ROBOT_TYPE,
                                 use_videos=True, **kw)


def _clean_orphans(root: Path, total_episodes: int) -> None:
    """Remove what a killed build left behind: staging images and files past the last committed episode."""
    from lerobot.datasets.io_utils import load_episodes

    if (root / "images").exists():
        shutil.rmtree(root / "images")
    for tmp in root.glob("**/*.tmp"):
        tmp.unlink()
    if total_episodes == 0 or not (root / "meta" / "episodes").exists():
        return
    eps = load_episodes(root)
    keep = set()
    for col in eps.column_names:
        if col.endswith("chunk_index"):
            prefix = col[: -len("chunk_index")]
            for c, fi in zip(eps[col], eps[prefix + "file_index"]):
                keep.add((prefix, int(c), int(fi)))
    for sub, prefix_of in (("data", lambda p: "data/"), ("videos", lambda p: f"videos/{p.parts[-3]}/")):
        for path in (root / sub).glob("**/file-*.*"):
            try:
                chunk = int(path.parent.name.split("-")[1])
                fidx = int(path.stem.split("-")[1])
            except (IndexError, ValueError):
                continue
            if (prefix_of(path), chunk, fidx) not in keep:
                log.warning("removing %s (left by an interrupted build, not part of the dataset)", path)
                path.unlink()


def _feed(ds, frames, task: str, bar) -> None:
    for frame in frames:
        frame["task"] = task
        ds.add_frame(frame)
        _backpressure(ds)
        bar.update(1)


def _backpressure(ds, limit: int = 16) -> None:
    """Keep the streaming encoders' queues short (LeRobot drops frames when they are full; ours never fill,
    since the queue size is unbounded, so this bounds memory), and short enough that the frames still queued
    when an episode's last frame is fed drain quickly: the episode's save waits for them with one encoder
    busy and a core idle (a limit of 64 made that tail ~80 ms of a 15 s episode's ~1.3 s)."""
    enc = getattr(getattr(ds, "writer", None), "_streaming_encoder", None)
    queues = getattr(enc, "_frame_queues", None) or {}
    while any(q.qsize() > limit for q in queues.values()):
        time.sleep(0.002)


def _episode_record(index: int, path: Path, raw_root: Path, session, frames, cfg: BuildConfig) -> dict:
    ep = session.episode
    rel = str(path.relative_to(raw_root)) if path.is_relative_to(raw_root) else path.name
    return {
        "episode_index": index,
        "raw": rel,
        "raw_bytes": path.stat().st_size,
        "task": ep.task if ep else cfg.default_task,
        "play": ep.play if ep else cfg.default_play,
        "success": ep.success if ep else None,
        "operator": ep.operator if ep else "",
        "notes": ep.notes if ep else "",
        "source": ep.source if ep else "ros2bag",
        "seed": ep.seed if ep else None,
        "complete": session.complete,
        "truncation": session.truncation,
        "frames": len(frames),
        "t0_ns": frames.sync.t0_ns,
        "K": frames.K.tolist() if frames.K is not None else None,
        "extrinsics": session.extrinsics.tolist() if session.extrinsics is not None else None,
        "image_size": list(frames.size),
    }


def _load(cfg: BuildConfig, path: Path, size: tuple[int, int] | None):
    """Read and synchronise one raw session: (session, frames); raises SyncRefused with the reasons."""
    return load_session_frames(path, cfg.topics, cfg.sync, cfg.truncated, size)


def _build_one(cfg: BuildConfig, path: Path, raw_root: Path, root: Path, size: tuple[int, int] | None,
               built: list[dict], refused: list[dict], loaded: Future) -> tuple[int, int] | None:
    """Append one raw session as a dataset episode (or record why it is refused); returns the image size.

    ``loaded`` is the future of :func:`_load` for this path (read ahead while the previous episode encoded)."""
    try:
        session, frames = loaded.result()
    except SyncRefused as exc:
        rec = {"raw": str(path), "reasons": exc.reasons,
               "reports": {k: r.as_dict() for k, r in exc.reports.items()}}
        refused.append(rec)
        log.warning("%s", exc)
        tqdm.write(f"refused {path}: {'; '.join(exc.reasons)}") if cfg.progress else None
        return size
    if size is None:
        size = frames.size
    ds = _open_dataset(cfg, root, size)
    index = ds.meta.total_episodes
    record = _episode_record(index, path, raw_root, session, frames, cfg)
    try:
        with tqdm(total=len(frames), desc=f"  {path.name}", unit="frame", leave=False,
                  disable=not cfg.progress) as bar:
            _feed(ds, frames, record["task"], bar)
        # The sidecar line goes first: a line whose index the dataset does not hold is ignored on resume.
        sidecar.add_episode(root, record)
        sidecar.write_json(sidecar.sync_report_path(root, index),
                           {"episode_index": index, "raw": record["raw"], "fps": cfg.sync.fps,
                            "t0_ns": frames.sync.t0_ns, "ticks": len(frames),
                            "streams": {k: r.as_dict() for k, r in frames.sync.reports.items()}})
        ds.save_episode()
    finally:
        ds.finalize()  # every episode is committed on its own: a kill -9 cannot touch earlier ones
    built.append(record)
    return size


def build(cfg: BuildConfig) -> BuildSummary:
    if cfg.truncated not in TRUNCATED:
        raise ValueError(f"truncated must be one of {TRUNCATED}, got {cfg.truncated!r}")
    raw_root = Path(cfg.raw)
    paths = list_sessions(raw_root)
    if not paths:
        raise RawSessionError(raw_root, "no .mcap sessions found")
    raw_root = raw_root if raw_root.is_dir() else raw_root.parent
    root = dataset_root(cfg.repo_id, cfg.root)
    t_start = time.perf_counter()

    committed = _committed_episodes(root)
    done = {r["raw"] for r in sidecar.episodes(root, committed)}
    todo = [p for p in paths if (str(p.relative_to(raw_root))) not in done]
    skipped = [str(p) for p in paths if str(p.relative_to(raw_root)) in done]
    if cfg.max_episodes:
        todo = todo[: cfg.max_episodes]
    built, refused = [], []
    size = (cfg.width, cfg.height) if cfg.width and cfg.height else None
    if committed:
        _clean_orphans(root, committed)
    if root.exists():
        remove_partial_files(root)  # an interrupted save's unfinished parquet (LeRobot never reads these)
    import datasets

    datasets.disable_progress_bars()  # LeRobot's per-episode "Map" bars; ours show the build's progress
    # The next session is read and synchronised in a background thread while the current one is fed to the
    # encoders and saved (the encoders' flush and LeRobot's episode save leave a core idle otherwise). It
    # needs the dataset's image size, known once the first episode is loaded.
    with image_stats(cfg.encoder.image_stats_every), skip_noop_image_embedding(), atomic_parquet_files(), \
            lean_episode_index(), frozen_heap(), quiet_codecs(), \
            ThreadPoolExecutor(1, thread_name_prefix="build-read-ahead") as pool:
        ahead = None
        for i, path in enumerate(tqdm(todo, desc="build episodes", unit="ep", disable=not cfg.progress)):
            loaded, ahead = ahead, None
            if loaded is None:
                loaded = pool.submit(_load, cfg, path, size)
                if size is None and loaded.exception() is None:  # the first episode fixes the size: wait for it
                    size = loaded.result()[1].size
            if i + 1 < len(todo) and size is not None:
                ahead = pool.submit(_load, cfg, todo[i + 1], size)
            try:
                size = _build_one(cfg, path, raw_root, root, size, built, refused, loaded)
            except BaseException:
                if ahead is not None:
                    ahead.cancel()
                raise
    n_frames = sum(r["frames"] for r in built)
    ep_seconds = n_frames / cfg.sync.fps
    for rec in refused:
        sidecar.add_refusal(root, rec) if root.exists() else None
    if built:
        sidecar.write_json(sidecar.sidecar_dir(root) / "build.json",
                           {"topics": asdict(cfg.topics), "sync": asdict(cfg.sync), "encoder": asdict(cfg.encoder),
                            "image_size": list(size) if size else None})
    return BuildSummary(str(root), built, skipped, refused, n_frames, time.perf_counter() - t_start, ep_seconds)


@contextmanager
def frozen_heap():
    """While building, the collector leaves what existed before the build alone (``gc.freeze``).

    Everything imported for the build (torch, datasets, LeRobot: millions of objects) is otherwise rescanned
    by each full collection, 0.2-0.35 s with the interpreter lock held, so the encoder threads stop for it;
    a 6-episode build spent 0.4-0.7 s there, 0.2 s with the heap frozen. Objects made during the build are
    collected as usual; the freeze is undone afterwards, and whatever garbage it held back is collected by
    the next full collection (no ``gc.collect()`` first: with LeRobot's stack loaded that alone takes
    ~0.3 s)."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def _committed_episodes(root: Path) -> int:
    import json

    info = root / "meta" / "info.json"
    if not info.is_file():
        return 0
    try:
        return int(json.loads(info.read_text())["total_episodes"])
    except (json.JSONDecodeError, KeyError, ValueError) as exc:
        raise ValueError(f"{info}: unreadable dataset info ({exc}); the dataset is inconsistent") from None


def _describe(enc: EncoderConfig) -> str:
    """The encoder preset in a few words, e.g. ``fast (h264 ultrafast colour, lossless HEVC depth)``."""
    rgb = f"{enc.rgb_codec} {enc.rgb_preset}".strip() if enc.rgb_codec else "LeRobot's default"
    return f"{enc.name} ({rgb} colour, lossless HEVC depth)"


@hydra_stage("build", BuildConfig, config_name="build")
def run(cfg: BuildConfig) -> int:
    s = build(cfg)
    print(f"dataset {s.root}: built {len(s.built)} episode(s), {s.frames} frames "
          f"({s.episode_seconds:.1f} s of data in {s.seconds:.1f} s, {s.realtime_factor:.1f}x real time); "
          f"{len(s.skipped)} already built; {len(s.refused)} refused; encoders: {_describe(cfg.encoder)}")
    for r in s.refused:
        print(f"  refused {r['raw']}: {'; '.join(r['reasons'])}")
    return 1 if (cfg.fail_on_refusal and s.refused) else 0


main = run
