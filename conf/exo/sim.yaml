# The leader arm emulated (exoskeleton.emulator on a pty): the caller fills bus.port with the emulator's device.
defaults:
  - exo_schema
  - _self_

bus:
  port: ""
  baud_rate: 4000000
calibration: exo_calibration.json
