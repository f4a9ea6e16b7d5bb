# H.264 colour + lossless HEVC depth at the fastest presets, depth keyframes every 20 frames (x265 lossless
# is ~3x faster than with LeRobot's g=2): the build's default.
defaults:
  - encoder_schema
  - _self_

name: fast
rgb_codec: h264
rgb_preset: ultrafast
rgb_crf: 23
depth_preset: ultrafast
gop: 2
depth_gop: 20
streaming: true
