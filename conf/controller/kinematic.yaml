# MPPI with kinematic rollouts and the kinematic + active-force costs (no learned model).
defaults:
  - controller_schema
  - _self_

name: kinematic
rollout: kinematic
costs: [joint_limits, self_collision, ee_pose, effort, posture, active_force]
rescoring: none
