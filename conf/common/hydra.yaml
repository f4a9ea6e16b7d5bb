# @package _global_
# Where stage runs write Hydra's logs and any relative outputs: one folder per stage and run.
hydra:
  run:
    dir: outputs/${hydra:job.config_name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${hydra:job.config_name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}
  job:
    chdir: false
