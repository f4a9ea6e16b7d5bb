"""ROS 2 message definitions of a raw session (the text stored as MCAP Schema records, ``ros2msg``).

Definitions are the upstream ROS 2 ones (sensor_msgs, std_msgs, geometry_msgs, tf2_msgs) so Foxglove and
``ros2 bag`` decode our files, and a bag recorded by realsense-ros or a Kortex driver is read by the same
code. The one message of our own is ``tactic_msgs/msg/SkinForces`` (forces of the 22 pads with a header).
Each definition is followed by its dependencies in the ``MSG: <type>`` form that rosbag2 writes.
"""

from __future__ import annotations

_SEP = "=" * 80

_DEFS: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "sensor_msgs/RegionOfInterest": "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Transform": "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    "sensor_msgs/msg/Image": (
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n"
    ),
    "sensor_msgs/msg/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
    "sensor_msgs/msg/CameraInfo": (
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\n"
        "float64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n"
    ),
    "sensor_msgs/msg/JointState": (
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    ),
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    # Ours: filtered forces of the skin pads (N), in the order of tactic_data.robot.TAXELS, with a per-pad
    # status (0 ok, 1 stale, 2 saturated, 3 disconnected board, 4 inactive channel).
    "tactic_msgs/msg/SkinForces": "std_msgs/Header header\nstring[] name\nfloat32[] force\nuint8[] status\n",
}

_DEPS: dict[str, tuple[str, ...]] = {
    "std_msgs/Header": ("builtin_interfaces/Time",),
    "geometry_msgs/Transform": ("geometry_msgs/Vector3", "geometry_msgs/Quaternion"),
    "geometry_msgs/TransformStamped": ("std_msgs/Header", "geometry_msgs/Transform"),
    "sensor_msgs/msg/Image": ("std_msgs/Header",),
    "sensor_msgs/msg/CompressedImage": ("std_msgs/Header",),
    "sensor_msgs/msg/CameraInfo": ("std_msgs/Header", "sensor_msgs/RegionOfInterest"),
    "sensor_msgs/msg/JointState": ("std_msgs/Header",),
    "tf2_msgs/msg/TFMessage": ("geometry_msgs/TransformStamped",),
    "tactic_msgs/msg/SkinForces": ("std_msgs/Header",),
}

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
SKIN_FORCES = "tactic_msgs/msg/SkinForces"
MESSAGE_TYPES = (IMAGE, COMPRESSED_IMAGE, CAMERA_INFO, JOINT_STATE, TF_MESSAGE, SKIN_FORCES)


def _closure(name: str, seen: list[str]) -> list[str]:
    for dep in _DEPS.get(name, ()):
        if dep not in seen:
            seen.append(dep)
            _closure(dep, seen)
    return seen


def msgdef(name: str) -> str:
    """The full ``ros2msg`` text of ``name`` (its definition, then every dependency once)."""
    if name not in _DEFS:
        raise KeyError(f"no ROS 2 message definition for {name!r}; known: {sorted(_DEFS)}")
    parts = [_DEFS[name]]
    for dep in _closure(name, []):
        parts.append(f"{_SEP}\nMSG: {dep}\n{_DEFS[dep]}")
    return "\n".join(parts)
