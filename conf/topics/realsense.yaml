# A ROS 2 bag from realsense-ros (camera namespace "camera", align_depth enabled) and a Kortex driver.
defaults:
  - topics_schema
  - _self_

name: realsense
rgb: /camera/camera/color/image_raw
rgb_info: /camera/camera/color/camera_info
depth: /camera/camera/aligned_depth_to_color/image_raw
depth_info: /camera/camera/aligned_depth_to_color/camera_info
joints: /joint_states
tactile: /skin/forces
exo: ""
action: ""
tf_static: /tf_static
joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6, joint_7]
depth_unit_m: 0.001
camera_frame: camera_color_optical_frame
base_frame: base_link
