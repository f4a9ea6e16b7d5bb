"""Push and pull a dataset: any fsspec URL (``file://``, ``s3://`` through s3fs ...) or the Hugging Face Hub.

fsspec transfers copy every file of the dataset root (LeRobot's files and ``meta/tactic/``) byte for byte
and check each size after the copy. Hub transfers go through LeRobot (``push_to_hub`` and a download
into ``root``), which uses huggingface_hub.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm


@dataclass
class StorageOptions:
    endpoint_url: str = ""  # S3 endpoint (e.g. http://127.0.0.1:8333 for a local SeaweedFS); "" = AWS
    key: str = ""  # access key ("" = from the environment / AWS config)
    secret: str = ""  # secret key ("" = from the environment / AWS config)
    anon: bool = False  # anonymous access
    extra: dict[str, str] = field(default_factory=dict)  # other fsspec storage options


def _fs(url: str, opts: StorageOptions | None):
    import fsspec

    kw: dict = {}
    opts = opts or StorageOptions()
    if url.startswith("s3://"):
        if opts.endpoint_url:
            kw["endpoint_url"] = opts.endpoint_url
        if opts.key:
            kw["key"], kw["secret"] = opts.key, opts.secret
        if opts.anon:
            kw["anon"] = True
    kw.update(opts.extra)
    fs, path = fsspec.core.url_to_fs(url, **kw)
    return fs, path.rstrip("/")


def _local_files(root: Path) -> list[Path]:
    # LeRobot never uploads its staging images; neither do we.
    return sorted(p for p in root.rglob("*") if p.is_file() and "images" not in p.relative_to(root).parts[:1])


def push_fsspec(root: str | Path, url: str, opts: StorageOptions | None = None, progress: bool = True) -> int:
    """Copy the dataset at ``root`` to ``url``; returns the number of bytes sent."""
    root = Path(root)
    if not (root / "meta" / "info.json").is_file():
        raise FileNotFoundError(f"{root}: not a LeRobot dataset (no meta/info.json)")
    fs, base = _fs(url, opts)
    if url.startswith("s3://"):
        bucket = base.split("/")[0]
        if not fs.exists(bucket):
            fs.mkdir(bucket)
    files = _local_files(root)
    total = sum(p.stat().st_size for p in files)
    with tqdm(total=total, unit="B", unit_scale=True, desc=f"push {url}", disable=not progress) as bar:
        for p in files:
            dest = f"{base}/{p.relative_to(root).as_posix()}"
            fs.makedirs(dest.rsplit("/", 1)[0], exist_ok=True)
            fs.put_file(str(p), dest)
            remote = fs.size(dest)
            if remote != p.stat().st_size:
                raise OSError(f"{dest}: {remote} bytes after upload, local file has {p.stat().st_size}")
            bar.update(p.stat().st_size)
    return total


def pull_fsspec(url: str, root: str | Path, opts: StorageOptions | None = None, overwrite: bool = False,
                progress: bool = True) -> int:
    """Copy the dataset at ``url`` into ``root``; returns the number of bytes received."""
    root = Path(root)
    if root.exists() and any(root.iterdir()) and not overwrite:
        raise FileExistsError(f"{root}: not empty; pull into a new root or pass overwrite=true")
    fs, base = _fs(url, opts)
    if not fs.exists(f"{base}/meta/info.json"):
        raise FileNotFoundError(f"{url}: no LeRobot dataset there (no meta/info.json)")
    remote = [p for p in fs.find(base) if not p.endswith("/")]
    sizes = {p: fs.size(p) for p in remote}
    with tqdm(total=sum(sizes.values()), unit="B", unit_scale=True, desc=f"pull {url}", disable=not progress) as bar:
        for p in remote:
            rel = p[len(base):].lstrip("/")
            dest = root / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            tmp = dest.with_name(dest.name + ".part")
            fs.get_file(p, str(tmp))
            if tmp.stat().st_size != sizes[p]:
                raise OSError(f"{p}: got {tmp.stat().st_size} bytes, remote file has {sizes[p]}")
            tmp.replace(dest)
            bar.update(sizes[p])
    return sum(sizes.values())


def push_hub(repo_id: str, root: str | Path, private: bool = False, branch: str = "") -> None:
    """Upload through LeRobot's ``push_to_hub`` (huggingface_hub; needs a token: ``hf auth login``)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root)
    ds.push_to_hub(branch=branch or None, private=private, tags=["tactic", "kinova-gen3", "tactile"])


def pull_hub(repo_id: str, root: str | Path, revision: str = "") -> Path:
    """Download ``repo_id`` from the Hub into ``root`` through LeRobot (every file, incl. meta/tactic/)."""
    from huggingface_hub import snapshot_download

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root)
    # LeRobot's own download fetches the files it knows of; meta/tactic/ comes with the same snapshot.
    snapshot_download(repo_id, repo_type="dataset", revision=revision or None, local_dir=root)
    LeRobotDataset(repo_id, root=root)  # loads (and would complete) the dataset the LeRobot way
    return root
