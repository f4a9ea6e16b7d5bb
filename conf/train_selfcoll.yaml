# tactic train-selfcoll: label random configurations with coal capsule distances, fit the [256, 64] MLP.
defaults:
  - train_selfcoll_schema
  - common/hydra
  - _self_

samples: 20000
hidden: [256, 64]
dropout: 0.1
out: outputs/selfcoll/selfcoll_gen3
