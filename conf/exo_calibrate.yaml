# tactic exo-calibrate: hold the exoskeleton at `posture` (robot joint angles, rad) and record its offsets.
defaults:
  - exo_calibrate_schema
  - exo: hardware
  - common/hydra
  - _self_

posture: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
samples: 100
max_spread_rad: 0.01
out: exo_calibration.json
