# 3d_maze: a wall and pillars between the arm and an end-effector goal pose low behind the wall.
defaults:
  - maze_schema
  - _self_

name: maze
episode_seconds: 20.0
goal_position_tol: 0.03     # m
goal_angle_tol_deg: 15.0
f_safe: 20.0                # N: control steps with any pad above count as violations
wall_x: [0.44, 0.50]        # wall near face, m
wall_height: [0.28, 0.33]   # wall top, m
goal_wall_gap: [0.048, 0.068]
goal_y: [-0.12, 0.12]
goal_z: [0.15, 0.21]
pillar_count: 2
camera_pos: [1.4, -0.9, 1.1]
camera_lookat: [0.45, 0.0, 0.25]
