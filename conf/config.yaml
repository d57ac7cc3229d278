# dvs-rg training: python -m dvs_rg.train +experiment=rg
defaults:
  - train_schema
  - env: merge
  - scenario: paper
  - algo: ppo
  - model: graph
  - logger: tensorboard
  - faults@env.faults: none
  - _self_

seed: 0
smoke: false
resume: null
out_dir: ${hydra:runtime.output_dir}

hydra:
  run:
    dir: outputs/${experiment}/seed${seed}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${experiment}_seed${seed}
  job:
    chdir: false
