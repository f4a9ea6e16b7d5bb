# tactic sim: run scripted-expert (or random-play) episodes of a simulated task and draw them in rerun.
defaults:
  - sim_schema
  - task: maze
  - camera: d455_320x240
  - common/hydra
  - _self_

policy: expert        # expert | random
seed: 0               # episode i uses seed + i
episodes: 1
rrd: sim_${task.name}.rrd
render_every: 2       # camera frame in the .rrd every 2 control steps (20 Hz)
controller:
  kp: [200.0, 200.0, 200.0, 200.0, 80.0, 80.0, 50.0]   # joint stiffness, N·m/rad
  kd: [30.0, 30.0, 30.0, 25.0, 6.0, 6.0, 4.0]          # joint damping, N·m·s/rad
  max_tracking_error: 0.15                             # rad, anti-windup bound on q_ref - q
