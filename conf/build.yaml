# tactic build: raw MCAP sessions (or a ROS 2 bag) -> the 40 Hz LeRobot dataset, incrementally.
defaults:
  - build_schema
  - topics: tactic
  - build_encoder@encoder: fast
  - common/hydra
  - _self_

raw: datasets/raw/tactic_sim
repo_id: local/tactic_sim
root: ""
width: 0
height: 0
truncated: skip
