# dvs-rg training: python -m dvs_rg.train +experiment=rg
defaults:
  - train_schema
  - env: merge
  - scenario: paper
  - algo: ppo
  - model: graph
  - logger: tensorboard
  - faults@env.faults: none
  - override hydra/job_logging: dvs_rg  # conf/hydra/job_logging/dvs_rg.yaml
  - _self_

seed: 0
smoke: false
resume: null
out_dir: ${hydra:runtime.output_dir}

hydra:
  run:
    # outputs/<experiment>/seed<k>/<time>; resume=RUN goes on in RUN's own folder
    dir: ${dvs_rg.run_dir:${resume},'outputs/${experiment}/seed${seed}/${now:%Y-%m-%d_%H-%M-%S}'}
  # no .hydra/ rewritten in a folder that a resume continues
  output_subdir: ${dvs_rg.output_subdir:${resume},${hydra.runtime.output_dir}}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${experiment}_seed${seed}
  job:
    chdir: false
  callbacks:
    folders:  # hydra.run.dir below a file: one error line
      _target_: dvs_rg.config.schemas.FolderCheck
