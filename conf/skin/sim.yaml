# The skin emulated: 4 boards x 800 Hz on loopback into the driver (the simulator feeds the pad forces).
defaults:
  - skin_schema
  - _self_

emulated: true
driver:
  bind_host: 127.0.0.1
  bind_port: 5005
  calibration: ""
  realtime_priority: 10  # the driver thread SCHED_FIFO below the control loop (20), as on hardware
