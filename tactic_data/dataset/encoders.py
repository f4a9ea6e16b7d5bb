"""Video encoder choices of the build (config group ``build_encoder``, chosen with ``build_encoder@encoder=<name>``): LeRobot's defaults or a faster set.

- ``lerobot``: LeRobot's own defaults (AV1/libsvtav1 colour, lossless HEVC 12-bit depth).
- ``fast``: H.264 colour and lossless HEVC depth at x264/x265's fastest presets (same depth fidelity).
Both keep LeRobot's depth quantiser (12-bit log), so depth decodes to millimetres either way.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from tactic_data.stage import register_schema


@dataclass
class EncoderConfig:
    name: str = "fast"  # preset name (for reports)
    rgb_codec: str = "h264"  # colour codec: h264, hevc, libsvtav1 ("" = LeRobot's default)
    rgb_preset: str = "ultrafast"  # codec speed preset ("" = codec default)
    rgb_crf: int = 23  # colour quality (lower = better, bigger)
    depth_preset: str = "ultrafast"  # x265 preset of the lossless depth stream ("" = LeRobot's default)
    gop: int = 2  # colour keyframe interval (LeRobot's default 2 keeps random access cheap for training)
    depth_gop: int = 0  # depth keyframe interval (0 = gop); lossless HEVC runs ~3x faster at 20 than at 2
    threads: int = 0  # encoder threads (0 = let the codec decide)
    streaming: bool = True  # feed frames straight to the encoders (no PNG round trip)
    extra_rgb: dict[str, str] = field(default_factory=dict)  # extra codec options, e.g. {tune: zerolatency}
    depth_x265_params: str = ""  # extra x265 parameters of the lossless depth stream, e.g. "ctu=16"
    image_stats_every: int = 1  # image/depth stats from every k-th frame (1 = every frame, LeRobot's streaming default)


register_schema("encoder_schema", EncoderConfig, group="build_encoder")


def encoder_preset(name: str) -> EncoderConfig:
    """A preset of conf/build_encoder/ as shipped, read without Hydra (for code already inside a Hydra app)."""
    from importlib.resources import files

    from omegaconf import OmegaConf

    path = files("tactic_conf") / "build_encoder" / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"no encoder preset {name!r} (conf/build_encoder/{name}.yaml)")
    node = OmegaConf.load(str(path))
    node.pop("defaults", None)
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EncoderConfig), node))


def lerobot_encoders(cfg: EncoderConfig):
    """(RGBEncoderConfig | None, DepthEncoderConfig | None) for LeRobotDataset.create/resume."""
    from lerobot.configs.video import DepthEncoderConfig, RGBEncoderConfig

    rgb = None
    if cfg.rgb_codec:
        kw = {"vcodec": cfg.rgb_codec, "g": cfg.gop, "crf": cfg.rgb_crf, "extra_options": dict(cfg.extra_rgb)}
        if cfg.rgb_preset:
            kw["preset"] = cfg.rgb_preset
        rgb = RGBEncoderConfig(**kw)
    depth = None
    if cfg.depth_preset:
        # x265's lossless mode, as LeRobot's default, without its per-episode info lines on stderr, and
        # without B-frames: with keyframes sparser than LeRobot's g=2, x265's open-GOP B-frames put leading
        # pictures before a keyframe in display order, and PyAV's keyframe seek then skips them (a query
        # for 0.45 s decodes from 0.5 s on and LeRobot raises FrameTimestampError).
        depth = DepthEncoderConfig(preset=cfg.depth_preset, g=cfg.depth_gop or cfg.gop,
                                   extra_options={"x265-params": ":".join(
                                       p for p in ("lossless=1:log-level=error:bframes=0", cfg.depth_x265_params)
                                       if p)})
    return rgb, depth


def histogram_of_counts(values: np.ndarray, counts: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """``np.histogram(x, bins=edges)[0]`` of data whose distinct ``values`` occur ``counts`` times: each value
    placed once (same bins, the last one closed on the right, values outside the edges left out)."""
    bins = np.searchsorted(edges, values, side="right") - 1
    bins[values == edges[-1]] = len(edges) - 2
    keep = (values >= edges[0]) & (values <= edges[-1])
    return np.bincount(bins[keep], weights=counts[keep], minlength=len(edges) - 1)


@contextmanager
def image_stats(every: int):
    """While building, LeRobot's streaming encoders update the image stats on every ``every``-th frame, and
    running statistics of 8/16-bit unsigned data are computed from value counts.

    Per-frame statistics of colour cost about as much CPU as encoding it, on the colour encoder thread,
    which is the build's critical path (its queue is the one that fills). LeRobot's own non-streaming path
    computes image stats on a sample of each episode's frames (about 100 of 500); ``every = 5`` matches
    that rate. Only the encoder threads' trackers sample; every other statistic (state, action, forces) is
    computed on all frames as before.

    ``RunningQuantileStats.update`` reduces an (N, channels) float32 copy of the frame along its long axis
    five times and sorts every channel for its histogram (~1.8 ms for a 320x240 colour frame). For unsigned
    integers of at most 16 bits (colour uint8, depth uint16 mm) the tracker here counts each channel's values
    once (``np.bincount``) and takes min, max, mean, mean of squares and the quantile histogram from the counts,
    then updates its running state exactly as LeRobot's does (same bin edges, same re-binning when the range
    grows): ~0.3 ms. The histograms are bin for bin LeRobot's; the moments are exact (float64) where LeRobot
    sums in float32, so they agree to float32 rounding (a test compares the two trackers). Other data goes
    through LeRobot's code unchanged.
    """
    from lerobot.datasets import compute_stats
    from lerobot.datasets.video_utils import _CameraEncoderThread

    base = compute_stats.RunningQuantileStats

    class ImageStats(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self._every = max(int(every), 1) if isinstance(threading.current_thread(), _CameraEncoderThread) else 1
            self._calls = 0

        def update(self, batch):
            calls, self._calls = self._calls, self._calls + 1
            if calls % self._every:
                return
            flat = np.asarray(batch)
            flat = flat.reshape(-1, flat.shape[-1])
            if flat.dtype.kind != "u" or flat.dtype.itemsize > 2 or len(flat) == 0:
                return super().update(batch)
            n, width = flat.shape
            values, counts = [], []
            for i in range(width):
                c = np.bincount(flat[:, i])
                v = np.flatnonzero(c)
                values.append(v)
                counts.append(c[v].astype(np.float64))
            new_min = np.array([v[0] for v in values], np.float32)
            new_max = np.array([v[-1] for v in values], np.float32)
            mean = np.array([v @ c for v, c in zip(values, counts)]) / n
            mean_sq = np.array([(v.astype(np.float64) ** 2) @ c for v, c in zip(values, counts)]) / n
            mean, mean_sq = mean.astype(np.float32), mean_sq.astype(np.float32)
            if self._count == 0:
                self._mean, self._mean_of_squares = mean.copy(), mean_sq.copy()
                self._min, self._max = new_min, new_max
                self._histograms = [np.zeros(self._num_quantile_bins) for _ in range(width)]
                self._bin_edges = [np.linspace(self._min[i] - 1e-10, self._max[i] + 1e-10, self._num_quantile_bins + 1)
                                   for i in range(width)]
            else:
                if width != self._mean.size:
                    raise ValueError("The length of new vectors does not match the initialized vector length.")
                changed = np.any(new_max > self._max) or np.any(new_min < self._min)
                self._max = np.maximum(self._max, new_max)
                self._min = np.minimum(self._min, new_min)
                if changed:
                    self._adjust_histograms()
            self._count += n
            self._mean += (mean - self._mean) * (n / self._count)
            self._mean_of_squares += (mean_sq - self._mean_of_squares) * (n / self._count)
            for i in range(width):
                self._histograms[i] += histogram_of_counts(values[i], counts[i], self._bin_edges[i])

    compute_stats.RunningQuantileStats = ImageStats
    try:
        yield
    finally:
        compute_stats.RunningQuantileStats = base


@contextmanager
def skip_noop_image_embedding():
    """While building, LeRobot's episode save skips ``embed_images`` when the features hold no image.

    ``embed_images`` maps ``datasets.table.embed_table_storage`` over the episode row by row to inline the
    bytes of ``datasets.Image`` columns. Our images are videos, so there is nothing to embed and the table
    it returns equals its input, yet the per-row map costs ~1.4 ms of main-thread CPU per frame, about a
    third of the build's. A dataset with image features goes through LeRobot's function unchanged.
    """
    from datasets.features.features import require_storage_embed
    from lerobot.datasets import dataset_writer

    base = dataset_writer.embed_images

    def embed_images(dataset):
        # the same test `embed_table_storage` applies per column: nothing changes without an embeddable feature
        return base(dataset) if require_storage_embed(dataset.features) else dataset

    dataset_writer.embed_images = embed_images
    try:
        yield
    finally:
        dataset_writer.embed_images = base


@contextmanager
def quiet_codecs():
    """While building, libav prints warnings and errors only, and LeRobot's codec choice is not logged: without
    this, libx264 writes its options banner (an info-level line of ~700 characters) on stderr for every
    episode's colour video, and LeRobot logs "Using video codec" twice per episode (the build's summary names
    the encoder preset once). libav's own default level (info) and the logger's level are restored afterwards."""
    import logging

    import av.logging

    codec_log = logging.getLogger("lerobot.configs.video")
    level = codec_log.level
    codec_log.setLevel(max(logging.WARNING, codec_log.getEffectiveLevel()))
    av.logging.set_libav_level(av.logging.WARNING)
    try:
        yield
    finally:
        av.logging.set_libav_level(av.logging.INFO)
        codec_log.setLevel(level)
