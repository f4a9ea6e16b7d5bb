# tactic deploy: the contact-aware MPPI controller in closed loop (simulator backend).
# Example: tactic deploy controller=kinematic task=maze task.wall_height=[0.03,0.05] episodes=5
defaults:
  - deploy_schema
  - mppi: default
  - controller: kinematic
  - task: maze
  - common/hydra
  - _self_

mode: lockstep
episodes: 1
seed: 0
rrd: deploy_${task.name}.rrd
summary: deploy_${task.name}.json
