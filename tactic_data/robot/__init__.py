"""The Kinova Gen3 7-DoF with its 22-pad skin: model, URDF, and kinematics.

Public API: :func:`gen3_urdf_path`, :data:`TAXELS`, :class:`Kinematics` (Pinocchio, one configuration)
and :class:`BatchedKinematics` (torch, any batch shape).
"""

from tactic_data.robot import gen3
from tactic_data.robot.batched import BatchedKinematics
from tactic_data.robot.kinematics import Kinematics, KinematicsResult
from tactic_data.robot.limits import check_configurations
from tactic_data.robot.mjcf import mjcf_string
from tactic_data.robot.skin import MOUNTS, N_TAXELS, TAXEL_NAMES, TAXELS, Taxel
from tactic_data.robot.urdf import gen3_urdf_path, urdf_string

__all__ = [
    "BatchedKinematics", "Kinematics", "KinematicsResult", "MOUNTS", "N_TAXELS", "TAXELS", "TAXEL_NAMES",
    "Taxel", "check_configurations", "gen3", "gen3_urdf_path", "urdf_string",
]
