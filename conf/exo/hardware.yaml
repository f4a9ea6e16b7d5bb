# The leader arm on its U2D2 adapter: 7 x XC330-M288-T (ids 1-7) and the XL330-M077-T trigger (id 8) at 4 Mbps.
defaults:
  - exo_schema
  - _self_

bus:
  port: /dev/ttyUSB0
  baud_rate: 4000000
calibration: exo_calibration.json
