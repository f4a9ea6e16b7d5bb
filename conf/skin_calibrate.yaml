# tactic skin-calibrate: fit raw -> N per channel (pairs=<csv> from the reference rig, or the emulated procedure).
defaults:
  - skin_calibrate_schema
  - skin: sim
  - common/hydra
  - _self_

pairs: ""
out: skin_calibration.json
pairs_out: skin_calibration_pairs.csv
