# H.264 colour + lossless HEVC depth at the fastest presets: the build's default (>= 10x real time target).
defaults:
  - encoder_schema
  - _self_

name: fast
rgb_codec: h264
rgb_preset: ultrafast
rgb_crf: 23
depth_preset: ultrafast
gop: 2
streaming: true
