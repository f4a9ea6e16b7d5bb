# tactic deploy-ablation: the seed's Table III (contact-aware sampling without / with the QP projection).
defaults:
  - ablation_qp_schema
  - mppi: default
  - controller: kinematic
  - common/hydra
  - _self_

seeds: 10
out: ablation_qp.json
