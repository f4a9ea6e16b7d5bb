# LeRobot's own defaults: AV1 (libsvtav1) colour, lossless HEVC 12-bit depth (about 1.2x real time on 2 cores).
defaults:
  - encoder_schema
  - _self_

name: lerobot
rgb_codec: ""
rgb_preset: ""
depth_preset: ""
gop: 2
streaming: true
