# limb_repositioning: bring the manikin's near arm from an abducted pose to a goal configuration.
defaults:
  - limb_repositioning_schema
  - _self_

name: limb_repositioning
episode_seconds: 20.0
tolerance_deg: 8.0
hold_seconds: 0.5
start_abduction_deg: [50.0, 65.0]
goal_abduction_deg: [15.0, 30.0]
goal_elbow_deg: 0.0
camera_pos: [0.55, -1.25, 1.15]
camera_lookat: [0.55, 0.0, 0.15]
