"""Video encoder choices of the build (config group ``build_encoder``, chosen with ``build_encoder@encoder=<name>``): LeRobot's defaults or a faster set.

- ``lerobot``: LeRobot's own defaults (AV1/libsvtav1 colour, lossless HEVC 12-bit depth).
- ``fast``: H.264 colour and lossless HEVC depth at x264/x265's fastest presets (same depth fidelity).
Both keep LeRobot's depth quantiser (12-bit log), so depth decodes to millimetres either way.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager
from dataclasses import dataclass, field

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


@contextmanager
def sampled_image_stats(every: int):
    """While building, LeRobot's streaming encoders update the image stats on every ``every``-th frame.

    Per-frame quantile histograms of colour cost about as much CPU as encoding it. LeRobot's own
    non-streaming path computes image stats on a sample of each episode's frames (about 100 of 500);
    ``every = 5`` matches that rate. Only the encoder threads' trackers sample; every other statistic
    (state, action, forces) is computed on all frames as before.
    """
    if every <= 1:
        yield
        return
    from lerobot.datasets import compute_stats
    from lerobot.datasets.video_utils import _CameraEncoderThread

    base = compute_stats.RunningQuantileStats

    class SampledStats(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self._every = every if isinstance(threading.current_thread(), _CameraEncoderThread) else 1
            self._calls = 0

        def update(self, batch):
            calls, self._calls = self._calls, self._calls + 1
            if calls % self._every == 0:
                super().update(batch)

    compute_stats.RunningQuantileStats = SampledStats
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
