"""Dataset tools: `tactic dataset info|validate|push|pull|viz|recover [overrides]`."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

from tactic_data.dataset.transfer import StorageOptions
from tactic_data.stage import QUIET, hydra_stage

COMMANDS = ("info", "validate", "push", "pull", "viz", "recover")


@dataclass
class DatasetConfig:
    command: str = "info"  # info | validate | push | pull | viz | recover (set by the first argument)
    repo_id: str = "local/tactic_sim"  # LeRobot repo id (the Hub repo for hub push/pull)
    root: str = ""  # dataset root ("" = datasets/<repo_id>)
    url: str = ""  # push/pull target: an fsspec URL (file:///..., s3://bucket/path) or hf://<repo_id> for the Hub
    storage: StorageOptions = field(default_factory=StorageOptions)  # fsspec options (S3 endpoint, keys)
    overwrite: bool = False  # pull into a non-empty root
    private: bool = False  # hub push: private repository
    episode: int = 0  # viz: which episode
    every: int = 1  # viz: log every n-th frame
    rrd: str = ""  # viz: output file ("" = outputs/<dataset>_episode_<n>.rrd)
    file: str = ""  # recover: the interrupted raw session (.mcap)
    json: bool = False  # info/validate: print JSON instead of text
    decode_depth: bool = True  # validate: also decode first/last depth frame of each episode
    progress: bool = True  # tqdm bars


def _root(cfg: DatasetConfig) -> Path:
    from tactic_data.dataset.build import dataset_root

    return dataset_root(cfg.repo_id, cfg.root)


def _run(cfg: DatasetConfig) -> int:
    from tactic_data.dataset import inspect, transfer

    root = _root(cfg)
    if cfg.command == "info":
        d = inspect.dataset_info(root)
        print(json.dumps(d, indent=2) if cfg.json else inspect.format_info(d))
        return 0
    if cfg.command == "validate":
        problems = inspect.validate(root, decode_depth=cfg.decode_depth)
        if cfg.json:
            print(json.dumps({"root": str(root), "valid": not problems, "problems": problems}))
        elif problems:
            print(f"{root}: INVALID ({len(problems)} problem(s))", file=sys.stderr)
            for p in problems:
                print(f"  - {p}", file=sys.stderr)
        else:
            print(f"{root}: valid")
        return 1 if problems else 0
    if cfg.command in ("push", "pull"):
        if not cfg.url:
            raise ValueError(f"dataset {cfg.command} needs url=<fsspec URL or hf://<repo_id>>")
        if cfg.url.startswith("hf://"):
            repo = cfg.url[len("hf://"):] or cfg.repo_id
            if cfg.command == "push":
                transfer.push_hub(repo, root, private=cfg.private)
            else:
                transfer.pull_hub(repo, root)
            print(f"{cfg.command}ed {root} {'to' if cfg.command == 'push' else 'from'} the Hub as {repo}")
            return 0
        if cfg.command == "push":
            n = transfer.push_fsspec(root, cfg.url, cfg.storage, progress=cfg.progress)
        else:
            n = transfer.pull_fsspec(cfg.url, root, cfg.storage, overwrite=cfg.overwrite, progress=cfg.progress)
        print(f"{cfg.command}ed {n} bytes: {root} {'->' if cfg.command == 'push' else '<-'} {cfg.url}")
        return 0
    if cfg.command == "viz":
        from tactic_data.dataset.viz import episode_to_rrd

        rrd = cfg.rrd or f"outputs/{root.name}_episode_{cfg.episode}.rrd"
        out = episode_to_rrd(root, cfg.episode, rrd, cfg.repo_id, every=cfg.every, progress=cfg.progress)
        print(f"rerun recording written to {out} (open with: rerun {out})")
        return 0
    if cfg.command == "recover":
        from tactic_data.raw import recover

        if not cfg.file:
            raise ValueError("dataset recover needs file=<interrupted .mcap>")
        print(f"recovered {cfg.file} -> {recover(cfg.file)}")
        return 0
    raise ValueError(f"unknown dataset command {cfg.command!r}; commands: {', '.join(COMMANDS)}")


stage = hydra_stage("dataset", DatasetConfig, config_name="dataset", hydra_overrides=QUIET)(_run)
run = _run


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: tactic dataset {{{'|'.join(COMMANDS)}}} [overrides]\n\n{__doc__}")
        return 0 if argv else 2
    if argv[0] not in COMMANDS:
        print(f"tactic dataset: unknown command {argv[0]!r}; commands: {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    return stage([f"command={argv[0]}", *argv[1:]])
