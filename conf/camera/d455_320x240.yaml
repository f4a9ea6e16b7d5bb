# RealSense D455-like colour + depth at 320x240 (intrinsics scaled from 640x480), 60 Hz.
defaults:
  - d455_schema
  - _self_

name: d455_320x240
width: 320
height: 240
focal_px_at_640: 385.0
fps: 60.0
