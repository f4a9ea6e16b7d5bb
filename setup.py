"""Package layout only (metadata lives in pyproject.toml): conf/ is installed as the package `tactic_conf`."""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["tactic_data*", "tactic_train*", "tactic_deploy*", "exoskeleton*"]) + ["tactic_conf"],
    package_dir={"tactic_conf": "conf"},
)
