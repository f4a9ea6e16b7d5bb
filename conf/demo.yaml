# tactic demo: the simulated end-to-end pipeline (the README's main job). `${out_dir}` in a command is
# replaced by out_dir. Steps grow as stages land: simulate -> record -> build -> label -> train -> deploy.
defaults:
  - demo_schema
  - common/hydra
  - _self_

out_dir: outputs/demo
steps:
  - name: robot model
    command: robot-info rrd=${out_dir}/robot_info.rrd
  - name: kinematics benchmark
    command: bench kinematics repeats=100 pinocchio_repeats=2
