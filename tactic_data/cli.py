"""``tactic <stage> [hydra overrides]``: one console command whose subcommands are the pipeline stages.

Stages are found through the ``tactic.stages`` entry-point group (see pyproject.toml), so each package
registers its own stages and nothing here imports upward. Each target is a :class:`tactic_data.stage.Stage`
(or any ``main(argv) -> int``); its module docstring's first line is its one-line help.
"""

from __future__ import annotations

import importlib
import sys
from importlib.metadata import entry_points

#: Stages of the product that are not built yet: they are listed and refuse to run.
PLANNED: dict[str, str] = {
    "label": "add proximity masks and progress labels to a dataset",
    "train-wm": "train the latent world model and its draft model",
    "train-iql": "train the goal-conditioned IQL value on world-model latents",
}


def _entry_points(group: str) -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=group)}


def _summary(target: str) -> str:
    module = target.split(":")[0]
    try:
        doc = importlib.import_module(module).__doc__ or ""
    except Exception as exc:  # a broken stage must not break --help for the others
        return f"(cannot import {module}: {exc})"
    return doc.strip().splitlines()[0] if doc.strip() else ""


def resolve(target: str):
    module, _, attr = target.partition(":")
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def stage_table(group: str = "tactic.stages", planned: dict[str, str] | None = None) -> list[tuple[str, str, bool]]:
    built = _entry_points(group)
    rows = [(name, _summary(t), True) for name, t in built.items()]
    rows += [(name, f"{text} [not built yet]", False) for name, text in (planned or {}).items() if name not in built]
    return sorted(rows)


def print_help(group: str, planned: dict[str, str] | None, usage: str) -> None:
    print(usage)
    print()
    rows = stage_table(group, planned)
    width = max((len(n) for n, _, _ in rows), default=8) + 2
    for name, summary, _ in rows:
        print(f"  {name:<{width}}{summary}")
    print()
    print("Each stage is a Hydra app: `tactic <stage> --help` shows its config, `--cfg job` prints it,")
    print("and `key=value` overrides any field (for example `tactic robot-info q='[0,0.5,0,1,0,0.5,0]'`).")


def dispatch(argv: list[str], group: str, planned: dict[str, str] | None, usage: str, what: str) -> int:
    if not argv or argv[0] in ("-h", "--help", "help"):
        print_help(group, planned, usage)
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    built = _entry_points(group)
    if name not in built:
        if planned and name in planned:
            print(f"tactic: {what} '{name}' is not built yet ({planned[name]}).", file=sys.stderr)
            return 3
        known = ", ".join(sorted(set(built) | set(planned or {})))
        print(f"tactic: unknown {what} '{name}'. Known: {known}", file=sys.stderr)
        return 2
    return int(resolve(built[name])(rest) or 0)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    return dispatch(argv, "tactic.stages", PLANNED, "usage: tactic <stage> [hydra overrides]\n\nStages:", "stage")


if __name__ == "__main__":
    sys.exit(main())
