"""Every frame of a built dataset decodes at its own timestamp: training samples any index, not a few."""

from __future__ import annotations

import pytest

from tactic_data.dataset import features as F
from tactic_data.raw import EpisodeInfo
from tactic_data.raw.synthetic import SyntheticStreams, write_synthetic_session


@pytest.fixture(scope="module")
def built_with_shipped_encoder(tmp_path_factory):
    """A dataset built with the encoder preset `tactic build` ships (conf/build_encoder/fast.yaml: sparse
    depth keyframes), not the dataclass defaults."""
    from tactic_data.dataset.build import BuildConfig, build
    from tactic_data.dataset.encoders import encoder_preset

    shipped = encoder_preset("fast")
    base = tmp_path_factory.mktemp("decode")
    (base / "raw").mkdir()
    write_synthetic_session(base / "raw" / "episode_000000.mcap", SyntheticStreams(seconds=4.0, seed=0),
                            EpisodeInfo(task="3d_maze", play="expert", operator="synthetic", seed=0))
    root = base / "ds"
    build(BuildConfig(raw=str(base / "raw"), repo_id="test/decode", root=str(root), progress=False,
                      encoder=shipped))
    return root, shipped


def test_every_frame_of_every_video_decodes_at_its_timestamp(built_with_shipped_encoder):
    """Seeking into the depth video must land on the queried frame for every index (regression: x265's
    open-GOP B-frames made PyAV skip the leading pictures before each keyframe, so LeRobot raised
    FrameTimestampError for several queries per keyframe interval)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root, shipped = built_with_shipped_encoder
    assert shipped.depth_gop > 2  # the case that needs it: keyframes sparser than LeRobot's g=2
    ds = LeRobotDataset("test/decode", root=root)
    failures = []
    for i in range(len(ds)):
        try:
            item = ds[i]
        except Exception as exc:  # noqa: BLE001 - the test reports every index that does not decode
            failures.append(f"index {i}: {type(exc).__name__}")
            continue
        assert item[F.DEPTH].shape[-2:] == item[F.RGB].shape[-2:]
    assert not failures, f"{len(failures)} of {len(ds)} frames do not decode: {failures[:5]}"
