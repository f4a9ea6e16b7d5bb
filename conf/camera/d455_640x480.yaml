# RealSense D455-like colour + depth at 640x480, 60 Hz.
defaults:
  - d455_schema
  - _self_

name: d455_640x480
width: 640
height: 480
focal_px_at_640: 385.0
fps: 60.0
