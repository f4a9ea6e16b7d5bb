"""Run the simulated end-to-end pipeline: every built stage in order, each as its own `tactic` process."""

from __future__ import annotations

import json
import logging
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from tactic_data.stage import hydra_stage

log = logging.getLogger(__name__)


@dataclass
class DemoStep:
    name: str = "???"  # label shown in the summary
    command: str = "???"  # `tactic` arguments, e.g. "robot-info rrd=outputs/demo/robot.rrd"


@dataclass
class DemoConfig:
    out_dir: str = "outputs/demo"  # where the steps write their artefacts (and the summary JSON)
    steps: list[DemoStep] = field(default_factory=list)  # the pipeline, in order
    stop_on_failure: bool = True  # stop at the first failing step


@hydra_stage("demo", DemoConfig, config_name="demo")
def run(cfg: DemoConfig) -> int:
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary, failed = [], False
    for i, step in enumerate(cfg.steps, 1):
        argv = shlex.split(step.command.replace("${out_dir}", str(out)))
        print(f"[demo {i}/{len(cfg.steps)}] {step.name}: tactic {' '.join(argv)}", flush=True)
        t0 = time.monotonic()
        rc = subprocess.call([sys.executable, "-m", "tactic_data.cli", *argv])
        summary.append({"step": step.name, "command": step.command, "returncode": rc,
                        "seconds": round(time.monotonic() - t0, 2)})
        if rc != 0:
            failed = True
            print(f"[demo] step '{step.name}' failed with exit code {rc}", file=sys.stderr)
            if cfg.stop_on_failure:
                break
    (out / "demo_summary.json").write_text(json.dumps(summary, indent=2))
    print(f"[demo] {'FAILED' if failed else 'done'}: summary in {out / 'demo_summary.json'}")
    return 1 if failed else 0


main = run
