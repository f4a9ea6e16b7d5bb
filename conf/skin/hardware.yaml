# The real skin: 4 Feather M0 boards sending to this machine on UDP 5005; calibration from `tactic skin-calibrate`.
defaults:
  - skin_schema
  - _self_

emulated: false
driver:
  bind_host: 0.0.0.0
  bind_port: 5005
  calibration: skin_calibration.json
  realtime_priority: 10
