"""Push and pull over fsspec: a local URL and a real S3 server (SeaweedFS) started on loopback."""

from __future__ import annotations

import hashlib
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tactic_data.dataset.transfer import StorageOptions, pull_fsspec, push_fsspec

REPO = Path(__file__).resolve().parents[2]
TACTIC = [sys.executable, "-m", "tactic_data.cli"]


def _digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_file_url_push_then_pull_is_byte_identical(built, tmp_path):
    _, root, _ = built
    url = (tmp_path / "remote" / "ds").as_uri()
    push_fsspec(root, url, progress=False)
    pulled = tmp_path / "pulled"
    pull_fsspec(url, pulled, progress=False)
    assert _digests(pulled) == _digests(root)
    with pytest.raises(FileExistsError, match="not empty"):
        pull_fsspec(url, pulled, progress=False)
    with pytest.raises(FileNotFoundError, match="no LeRobot dataset"):
        pull_fsspec((tmp_path / "nothing").as_uri(), tmp_path / "x", progress=False)


def _free_port() -> int:
    # SeaweedFS also binds port + 10000 (gRPC), so both must be free.
    for _ in range(200):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        if port + 10000 > 65535:
            continue
        try:
            with socket.socket() as s2:
                s2.bind(("127.0.0.1", port + 10000))
            return port
        except OSError:
            continue
    raise RuntimeError("no free port pair for SeaweedFS")


@pytest.fixture(scope="module")
def s3_endpoint(tmp_path_factory):
    """A SeaweedFS S3 server on loopback (the binary is built once by scripts/seaweedfs.sh and cached)."""
    build = subprocess.run([str(REPO / "scripts" / "seaweedfs.sh")], capture_output=True, text=True, timeout=1800)
    assert build.returncode == 0, f"scripts/seaweedfs.sh failed (needs Go):\n{build.stderr[-3000:]}"
    weed = build.stdout.strip().splitlines()[-1]
    data = tmp_path_factory.mktemp("seaweed")
    ports = {name: _free_port() for name in ("master", "volume", "filer", "s3")}
    cmd = [weed, "server", "-ip=127.0.0.1", "-ip.bind=127.0.0.1", f"-dir={data}", "-s3",
           f"-s3.port={ports['s3']}", f"-master.port={ports['master']}", f"-volume.port={ports['volume']}",
           f"-filer.port={ports['filer']}", "-s3.port.iceberg=0", "-s3.port.lance=0", "-master.telemetry=false"]
    log = open(data / "weed.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{ports['s3']}"
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                urllib.request.urlopen(url, timeout=2)
                break
            except OSError as exc:  # noqa: PERF203
                if getattr(exc, "code", None):  # an HTTP error answer means the server is up
                    break
                if proc.poll() is not None:
                    pytest.fail(f"weed exited: {(data / 'weed.log').read_text()[-2000:]}")
                time.sleep(0.5)
        else:
            pytest.fail(f"SeaweedFS did not answer on {url}: {(data / 'weed.log').read_text()[-2000:]}")
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)  # weed takes ~25 s to drain on SIGTERM; its data is a temporary directory
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        log.close()


@pytest.mark.slow
def test_s3_push_then_pull_through_loopback_seaweedfs_is_byte_identical(built, s3_endpoint, tmp_path):
    _, root, _ = built
    env = {**os.environ, "AWS_ACCESS_KEY_ID": "tactic", "AWS_SECRET_ACCESS_KEY": "tactic"}
    push = subprocess.run([*TACTIC, "dataset", "push", f"root={root}", "url=s3://tactic-datasets/synthetic",
                           f"storage.endpoint_url={s3_endpoint}", "progress=false"],
                          capture_output=True, text=True, timeout=600, env=env)
    assert push.returncode == 0, push.stderr[-3000:]
    pulled = tmp_path / "pulled"
    pull = subprocess.run([*TACTIC, "dataset", "pull", f"root={pulled}", "url=s3://tactic-datasets/synthetic",
                           f"storage.endpoint_url={s3_endpoint}", "progress=false"],
                          capture_output=True, text=True, timeout=600, env=env)
    assert pull.returncode == 0, pull.stderr[-3000:]
    assert _digests(pulled) == _digests(root)
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    assert LeRobotDataset("test/synthetic", root=pulled).meta.total_episodes == 2
    # The Python API with explicit credentials reads the same bytes.
    shutil.rmtree(pulled)
    pull_fsspec("s3://tactic-datasets/synthetic", pulled, StorageOptions(endpoint_url=s3_endpoint, key="tactic",
                                                                          secret="tactic"), progress=False)
    assert _digests(pulled) == _digests(root)
