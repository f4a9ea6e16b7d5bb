# tactic dataset info|validate|push|pull|viz|recover: tools over one LeRobot dataset.
defaults:
  - dataset_schema
  - common/hydra
  - _self_

repo_id: local/tactic_sim
root: ""
