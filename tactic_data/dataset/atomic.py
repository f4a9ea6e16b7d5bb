"""Parquet files of a LeRobot dataset appear only complete: a kill -9 mid-write leaves no half file.

LeRobot's writer opens ``data/.../file-NNN.parquet`` and ``meta/episodes/.../file-NNN.parquet`` with
``pyarrow.parquet.ParquetWriter`` and writes the footer only on close, while its loader reads every
``*.parquet`` it finds: a build killed inside an episode's save used to leave a footer-less file that made the
dataset unloadable until the next build removed it. While :func:`atomic_parquet_files` is active those writers
write ``<name>.partial`` and rename it to ``<name>`` on close (an atomic rename on POSIX), so a dataset on disk
holds its committed episodes and nothing LeRobot would try to read. Leftover ``*.partial`` files are removed by
:func:`remove_partial_files` (the build does it on start).
"""

from __future__ import annotations

import logging
import os
import types
from contextlib import contextmanager
from pathlib import Path

import pyarrow.parquet as pq

log = logging.getLogger(__name__)

PARTIAL = ".partial"


class AtomicParquetWriter(pq.ParquetWriter):
    """``pq.ParquetWriter`` that writes ``where + '.partial'`` and renames it to ``where`` on close."""

    def __init__(self, where, *args, **kwargs):
        self._final = Path(where)
        self._partial = self._final.with_name(self._final.name + PARTIAL)
        super().__init__(str(self._partial), *args, **kwargs)

    def close(self) -> None:
        was_open = self.is_open
        super().close()
        if was_open and self._partial.exists():
            os.replace(self._partial, self._final)


@contextmanager
def atomic_parquet_files():
    """Route LeRobot's dataset and episode-metadata parquet writers through :class:`AtomicParquetWriter`."""
    from lerobot.datasets import dataset_metadata, dataset_writer

    proxy = types.SimpleNamespace(**{k: getattr(pq, k) for k in dir(pq) if not k.startswith("__")})
    proxy.ParquetWriter = AtomicParquetWriter
    modules = (dataset_writer, dataset_metadata)
    saved = [m.pq for m in modules]
    for m in modules:
        m.pq = proxy
    try:
        yield
    finally:
        for m, original in zip(modules, saved):
            m.pq = original


def remove_partial_files(root: Path) -> list[Path]:
    """Delete the ``*.parquet.partial`` files an interrupted build left under ``root``; returns them."""
    removed = []
    for path in Path(root).glob(f"**/*.parquet{PARTIAL}"):
        log.warning("removing %s (an interrupted build's unfinished file)", path)
        path.unlink()
        removed.append(path)
    return removed
