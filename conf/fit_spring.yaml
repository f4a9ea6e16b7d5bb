# tactic fit-spring: k_spr of the active force cost from the contacts in a LeRobot dataset.
defaults:
  - fit_spring_schema
  - common/hydra
  - _self_

root: datasets/tactic_sim
f_min: 2.0
out: outputs/spring/spring.json
