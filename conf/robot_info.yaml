# tactic robot-info: print the Gen3 + skin model and draw it in rerun.
defaults:
  - robot_info_schema
  - common/hydra
  - _self_

q: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
rrd: robot_info.rrd
