"""The distribution: configs usable from a non-editable install; the datasets/ folder never shadows `datasets`."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_datasets_folder_has_a_readme_and_no_init():
    assert (ROOT / "datasets" / "README.md").exists()
    assert not (ROOT / "datasets" / "__init__.py").exists()
    import datasets  # the Hugging Face library LeRobot needs, not our folder

    assert "site-packages" in datasets.__file__


@pytest.mark.slow
def test_non_editable_install_ships_the_configs_and_runs_a_stage(tmp_path):
    wheel_dir, target = tmp_path / "wheel", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w",
                    str(wheel_dir), str(ROOT)], check=True, timeout=600)
    wheel = next(wheel_dir.glob("tactic-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    for needed in ("tactic_conf/robot_info.yaml", "tactic_conf/common/hydra.yaml", "tactic_conf/demo.yaml",
                   "tactic_data/robot/gen3.py", "exoskeleton/__init__.py"):
        assert needed in names, needed
    assert not any(n.startswith("datasets/") for n in names)
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                   check=True, timeout=600)
    env = {"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", "import tactic_conf, tactic_data.cli, sys; print(tactic_conf.__file__);"
                          "sys.exit(tactic_data.cli.main(['robot-info', 'rrd=']))"],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0].startswith(str(target))
    assert "tool_frame at q=" in out.stdout
