"""Turning a stage's ``run(cfg)`` into a Hydra app with a structured (dataclass) schema.

Every stage module follows the same shape (see ``tactic_data/robot/info.py``)::

    @dataclass
    class MyStageConfig:          # schema: a comment on every field
        episodes: int = 10        # how many episodes to record

    def run(cfg: MyStageConfig) -> dict: ...          # the loop; tests call this directly

    main = hydra_stage("my-stage", MyStageConfig, config_name="my_stage")(run)

``main(argv)`` composes ``conf/<config_name>.yaml`` (whose defaults list starts with
``<config_name>_schema``) with the command-line overrides; a mistyped key or a wrong type fails before
``run`` starts with Hydra's message naming the key.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import hydra
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

CONFIG_PATH = "pkg://tactic_conf"  # conf/ is installed as the package `tactic_conf`


@dataclass
class Stage:
    name: str
    schema: type
    config_name: str
    run: Callable[[Any], Any]
    hydra_overrides: tuple[str, ...] = ()

    def __call__(self, argv: Sequence[str] | None = None) -> int:
        argv = list(sys.argv[1:] if argv is None else argv)
        outcome: dict[str, Any] = {}

        @hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name=self.config_name)
        def _app(cfg) -> None:
            outcome["result"] = self.run(OmegaConf.to_object(cfg))

        saved = sys.argv
        sys.argv = [f"tactic {self.name}", *self.hydra_overrides, *argv]
        try:
            _app()
        finally:
            sys.argv = saved
        result = outcome.get("result")
        return int(result) if isinstance(result, int) and not isinstance(result, bool) else 0


def register_schema(name: str, node: type, group: str | None = None) -> None:
    ConfigStore.instance().store(name=name, node=node, group=group)


def hydra_stage(name: str, schema: type, config_name: str | None = None,
                hydra_overrides: Sequence[str] = ()) -> Callable[[Callable[[Any], Any]], Stage]:
    """Decorator: ``run(cfg) -> result`` becomes a :class:`Stage` (callable as ``main(argv) -> exit code``).

    With ``config_name=None`` the schema itself is the primary config (no YAML), which is what
    benchmarks use. A run function that returns an int sets the exit code.
    """

    def wrap(run: Callable[[Any], Any]) -> Stage:
        if config_name is None:
            cname = f"{name.replace('-', '_')}_config"
            register_schema(cname, schema)
        else:
            cname = config_name
            register_schema(f"{config_name}_schema", schema)
        return Stage(name, schema, cname, run, tuple(hydra_overrides))

    return wrap


#: Overrides for commands whose only output is what they print (benchmarks, info commands).
QUIET = ("hydra/job_logging=disabled", "hydra/hydra_logging=disabled", "hydra.output_subdir=null", "hydra.run.dir=.")
