# side_rollover: roll the supine manikin onto its side and hold it (turn beyond success_angle_deg for hold_seconds).
defaults:
  - side_rollover_schema
  - _self_

name: side_rollover
episode_seconds: 20.0
success_angle_deg: 60.0
hold_seconds: 1.0
manikin_x: [0.56, 0.62]
manikin_y: [-0.05, 0.05]
manikin_yaw_deg: [-5.0, 5.0]
near_arm_abduction_deg: [75.0, 90.0]   # the near arm laid out sideways, clear of the pushed flank
far_arm_abduction_deg: [0.0, 15.0]
camera_pos: [0.55, -1.25, 1.15]
camera_lookat: [0.6, 0.0, 0.15]
