"""The build skips LeRobot's per-row image embedding only where there is nothing to embed."""

from __future__ import annotations

import datasets
import numpy as np


def test_embedding_is_skipped_without_image_features_and_kept_with_them(tmp_path):
    from PIL import Image
    from lerobot.datasets import dataset_writer

    from tactic_data.dataset.encoders import skip_noop_image_embedding

    original = dataset_writer.embed_images
    plain = datasets.Dataset.from_dict({"x": [[1.0, 2.0], [3.0, 4.0]]},
                                       features=datasets.Features({"x": datasets.Sequence(datasets.Value("float32"))}))
    png = tmp_path / "a.png"
    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(png)
    with_images = datasets.Dataset.from_dict({"img": [str(png)]}, features=datasets.Features({"img": datasets.Image()}))
    with skip_noop_image_embedding():
        assert dataset_writer.embed_images is not original
        assert dataset_writer.embed_images(plain) is plain  # nothing to embed: the table as it was
        embedded = dataset_writer.embed_images(with_images)
        # LeRobot's own function ran: the image bytes are inlined, the path no longer needed
        assert embedded.with_format("arrow")[:]["img"][0]["bytes"].as_py() == png.read_bytes()
    assert dataset_writer.embed_images is original
