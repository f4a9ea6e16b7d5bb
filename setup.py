"""Package layout only (metadata lives in pyproject.toml): conf/ is installed as the package `tactic_conf`."""

from setuptools import find_namespace_packages, find_packages, setup

CONF_PACKAGES = ["tactic_conf"] + [f"tactic_conf.{p}" for p in find_namespace_packages("conf")]

setup(
    packages=find_packages(include=["tactic_data*", "tactic_train*", "tactic_deploy*", "exoskeleton*"]) + CONF_PACKAGES,
    package_dir={"tactic_conf": "conf"},
    package_data={p: ["*.yaml"] for p in CONF_PACKAGES},
)
