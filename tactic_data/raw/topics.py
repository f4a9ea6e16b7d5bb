"""Which topic carries which stream of a session (the topic map; conf/topics/*.yaml).

Roles are the product's stream names (DESIGN.md §5). Our recorder writes the ``tactic`` map; a ROS 2 bag
from realsense-ros and a Kortex driver is read through another map (``conf/topics/realsense.yaml``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tactic_data.stage import register_schema

#: Roles every build needs (the rest are optional: an episode without them gets zeros, flagged in the report).
REQUIRED_ROLES = ("rgb", "depth", "joints")
ROLES = ("rgb", "rgb_info", "depth", "depth_info", "joints", "tactile", "exo", "action", "tf_static")


@dataclass
class TopicMap:
    name: str = "tactic"  # name of this map (for reports)
    rgb: str = "/camera/color/image_raw/compressed"  # colour images: sensor_msgs/Image or CompressedImage
    rgb_info: str = "/camera/color/camera_info"  # sensor_msgs/CameraInfo of the colour camera
    depth: str = "/camera/depth/image_rect_raw"  # depth: sensor_msgs/Image 16UC1 (mm) / 32FC1 (m), or CompressedImage png
    depth_info: str = "/camera/depth/camera_info"  # sensor_msgs/CameraInfo of the depth stream
    joints: str = "/robot/joint_states"  # robot joint state (q rad, dq rad/s, tau N·m): sensor_msgs/JointState
    tactile: str = "/skin/forces"  # skin forces (N): tactic_msgs/SkinForces ("" when the bag has no skin)
    exo: str = "/exoskeleton/joint_states"  # leader-arm joints + 'trigger': sensor_msgs/JointState ("" if none)
    action: str = "/robot/command/joint_velocity"  # commanded joint velocities: JointState.velocity ("" if none)
    tf_static: str = "/tf_static"  # static transforms (camera extrinsics): tf2_msgs/TFMessage
    joint_names: list[str] = field(default_factory=list)  # pick/ order these joints of JointState ([] = first 7)
    depth_unit_m: float = 0.001  # metres per unit of integer depth images (16UC1 realsense: 0.001)
    camera_frame: str = "camera_color_optical_frame"  # TF child frame whose pose in the base is the extrinsic
    base_frame: str = "base_link"  # TF parent frame of the extrinsic

    def topic(self, role: str) -> str:
        if role not in ROLES:
            raise KeyError(f"unknown stream role {role!r}; roles: {ROLES}")
        return getattr(self, role)

    def roles_by_topic(self) -> dict[str, str]:
        return {getattr(self, r): r for r in ROLES if getattr(self, r)}


# conf/topics/<map>.yaml starts its defaults list with this schema, so a mistyped key fails at start.
register_schema("topics_schema", TopicMap, group="topics")
