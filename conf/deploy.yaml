# tactic deploy: the contact-aware MPPI controller in closed loop (simulator backend).
defaults:
  - deploy_schema
  - mppi: default
  - controller: kinematic
  - common/hydra
  - _self_

task: maze
mode: lockstep
episodes: 1
seed: 0
rrd: deploy_${task}.rrd
summary: deploy_${task}.json
