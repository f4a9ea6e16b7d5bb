# tactic record: teleoperated episodes -> raw MCAP sessions (one per episode) -> (incremental) dataset build.
# The embedded default: the MuJoCo arm + camera, the emulated skin boards into the UDP driver, and the
# emulated exoskeleton driven by the simulated operator (scripted expert / random play).
defaults:
  - record_schema
  - task: maze
  - camera: d455_320x240
  - skin: sim
  - exo: sim
  - topics@topics: tactic
  - topics@build.topics: tactic
  - build_encoder@build.encoder: fast
  - common/hydra
  - _self_

episodes: 2
play: mixed            # expert | random | mixed (alternating)
seed: null             # null: episode_NNNNNN.mcap gets scene seed N (a re-run goes on with new scenes)
episode_seconds: 0     # 0: the task's time limit
repo_id: local/tactic_sim_${task.name}
raw: datasets/raw/${repo_id}
build_after: true
robot: sim
camera_source: sim     # sim | replay (replay=<file.mcap>)
skin_source: udp       # udp (emulated boards -> driver) | direct
exo_source: emulator
trigger: exo           # exo (trigger handle) | auto (headless) | keyboard (Enter)
camera:
  segmentation: false  # the recorder stores colour + depth; labelling renders its own masks
skin:
  driver:
    bind_port: 0       # any free port (several recorders may run at once)
