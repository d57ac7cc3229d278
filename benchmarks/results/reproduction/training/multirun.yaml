hydra:
  run:
    dir: ${dvs_rg.run_dir:${resume},'outputs/${experiment}/seed${seed}/${now:%Y-%m-%d_%H-%M-%S}'}
  sweep:
    dir: benchmarks/results/reproduction/training
    subdir: ${experiment}_seed${seed}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
      console:
        format: '[%(name)s] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: console
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
        delay: true
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks:
    folders:
      _target_: dvs_rg.config.FolderCheck
  output_subdir: ${dvs_rg.output_subdir:${resume},${hydra.runtime.output_dir}}
  overrides:
    hydra:
    - hydra.sweep.dir=benchmarks/results/reproduction/training
    - hydra.mode=MULTIRUN
    task:
    - +experiment=rg,ppo
    - seed=0,1,2
    - resume=auto
    - logger.progress=false
  job:
    name: train
    chdir: false
    override_dirname: +experiment=rg,ppo,logger.progress=false,resume=auto,seed=0,1,2
    id: ???
    num: ???
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys: []
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/main
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/main/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      faults@env.faults: none
      logger: tensorboard
      model: graph
      algo: ppo
      scenario: paper
      env: merge
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: dvs_rg
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
env:
  sim:
    scenario: merge
    window_begin: 3000
    window_end: 5400
    warmup_begin: 2700
    control_interval: 30
    v_min: 12.88
    v_max: 30.76
    v_c_min: 5.0
    ttc_threshold: 3.0
    reward_form: gated
    time_to_teleport: -1
    leader_lookahead: 250.0
    controlled_areas: null
    demand_scale: 1.0
    onramp_scale: 1.0
    offramp_share: null
    heavy_share: null
    driver: paper
    demand_scale_range: null
    incident_probability: 0.0
    incident_edge: null
    incident_duration:
    - 600
    - 1200
    incident_speed: 1.0
  num_workers: 2
  demand_pool: 16
  eval_demand_seeds:
  - 10001
  - 10002
  - 10003
  - 10004
  - 10005
  - 10006
  - 10007
  - 10008
  paired_demand: false
  shared_limit: false
  action_step: null
  reward:
    form: paper
    w_efficiency: 0.5
    w_risk: 0.5
    system_ref: 200.0
  faults:
    kind: null
    rate: 0.0
    noise_std: 0.2
    lanes: null
    seed: 0
  pipe_timeout: 120.0
  max_worker_restarts: 2
  collector: parallel
  ray_address: local
model:
  state: graph
  embed_dim: 8
  hidden:
  - 64
  - 64
  critic_hidden: null
  activation: tanh
  squash: tanh
  share_encoder: false
  self_loops: true
  normalize_adjacency: false
  init_limit: null
  init_std: 1.0
  state_independent_scale: false
  critic_time: false
algo:
  name: ppo
  iterations: 50
  episodes_per_iteration: 1
  lr: 0.0003
  critic_lr: 0.001
  anneal_lr: true
  max_grad_norm: 0.5
  gamma: 0.99
  reward_loc: 0.65
  reward_scale: 1.0
  epochs: 30
  minibatch_size: 20
  gae_lambda: 0.95
  clip_epsilon: 0.2
  use_kl: true
  kl_coef: 0.2
  kl_target: 0.01
  beta_low: 0.5
  beta_high: 2.0
  alpha: 1.5
  entropy_coeff: 0.0
  critic_coeff: 0.5
  normalize_advantage: true
  advantage_norm: batch
  kl_stop: 1.5
  exploration: step
  exploration_rho: 0.9
  antithetic: false
  advantage: gae
logger:
  eval_every: 10
  eval_jobs: 2
  checkpoint_every: 5
  progress: false
  backend: tensorboard
  csv: true
  select: return
experiment: rg
seed: 0
smoke: false
resume: auto
resume_with_changes: false
out_dir: ${hydra:runtime.output_dir}
