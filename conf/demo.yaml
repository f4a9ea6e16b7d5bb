# tactic demo: the simulated end-to-end pipeline (the README's main job). `${out_dir}` in a command is
# replaced by out_dir. Each step is its own `tactic` process; artefacts land in out_dir. The label and
# world-model/IQL training stages join between build and deploy as they land.
defaults:
  - demo_schema
  - common/hydra
  - _self_

out_dir: outputs/demo
steps:
  - name: robot model
    command: robot-info rrd=${out_dir}/robot_info.rrd
  - name: simulate one scripted-expert maze episode
    command: sim task=maze episodes=1 rrd=${out_dir}/sim_maze.rrd
  - name: record 2 teleoperated maze episodes (emulated exoskeleton + skin) and build the LeRobot dataset
    command: record task=maze episodes=2 episode_seconds=6 repo_id=demo/tactic_sim_maze raw=${out_dir}/raw build.root=${out_dir}/dataset
  - name: validate the dataset
    command: dataset validate repo_id=demo/tactic_sim_maze root=${out_dir}/dataset
  - name: dataset summary
    command: dataset info repo_id=demo/tactic_sim_maze root=${out_dir}/dataset
  - name: draw episode 0 in rerun
    command: dataset viz repo_id=demo/tactic_sim_maze root=${out_dir}/dataset episode=0 rrd=${out_dir}/episode_0.rrd
  - name: closed-loop deploy (kinematic MPPI, maze)
    command: deploy controller=kinematic task=maze task.wall_height=[0.03,0.05] episodes=3 seed=0 min_success_rate=1.0 rrd=${out_dir}/deploy_maze.rrd summary=${out_dir}/deploy_maze.json
