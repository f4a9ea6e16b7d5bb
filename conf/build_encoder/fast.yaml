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
extra_rgb:
  x264-params: log=0  # x264 logs errors only (no per-episode statistics on stderr)
  threads: "1"  # one x264 thread per stream: the build already runs both streams and the reader in parallel
# x265 in the depth encoder's own thread, no pool of its own (less CPU than its 2-core pool; lossless either way)
depth_x265_params: pools=none:frame-threads=1
image_stats_every: 5  # image stats on every 5th frame (LeRobot's non-streaming path samples ~100 of 500)
