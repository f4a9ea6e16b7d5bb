"""The Kinova Gen3 7-DoF with its 22-pad skin: model, URDF, and kinematics.

Public API: :func:`gen3_urdf_path`, :data:`TAXELS`, :class:`Kinematics` (Pinocchio, one configuration)
and :class:`BatchedKinematics` (torch, any batch shape). The model and skin tables import with numpy only;
the kinematics (torch, Pinocchio) and the URDF/MJCF writers (scipy) load on first use, so that a reader of
the dataset's names (``tactic_data.dataset.features``) does not pay for torch.
"""

from importlib import import_module

from tactic_data.robot import gen3
from tactic_data.robot.skin import MOUNTS, N_TAXELS, TAXEL_NAMES, TAXELS, Taxel

_LAZY = {
    "BatchedKinematics": "tactic_data.robot.batched",
    "Kinematics": "tactic_data.robot.kinematics",
    "KinematicsResult": "tactic_data.robot.kinematics",
    "check_configurations": "tactic_data.robot.limits",
    "mjcf_string": "tactic_data.robot.mjcf",
    "gen3_urdf_path": "tactic_data.robot.urdf",
    "urdf_string": "tactic_data.robot.urdf",
}

__all__ = [
    "BatchedKinematics", "Kinematics", "KinematicsResult", "MOUNTS", "N_TAXELS", "TAXELS", "TAXEL_NAMES",
    "Taxel", "check_configurations", "gen3", "gen3_urdf_path", "mjcf_string", "urdf_string",
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'tactic_data.robot' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
