env:
  sim:
    scenario: lanedrop
    window_begin: 3600
    window_end: 14400
    warmup_begin: 3000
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
    driver: eidm
    demand_scale_range: null
    incident_probability: 0.0
    incident_edge: null
    incident_duration:
    - 600
    - 1200
    incident_speed: 1.0
    peak_level:
    - 0.95
    - 1.05
    peak_shoulder:
    - 0.4
    - 0.5
    peak_onset:
    - 600
    - 6000
    peak_duration:
    - 1800
    - 2400
    peak_ramp: 300
    demand_step: 300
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
  - 10009
  - 10010
  - 10011
  - 10012
  paired_demand: true
  shared_limit: false
  action_step: null
  reward:
    form: system
    w_efficiency: 0.5
    w_risk: 0.5
    system_ref: 200.0
  faults:
    kind: null
    rate: 0.0
    noise_std: 0.2
    lanes: null
    seed: 0
  base:
    controller: null
    settings: {}
  pipe_timeout: 120.0
  max_worker_restarts: 2
  collector: parallel
  ray_address: local
model:
  state: flat
  embed_dim: 8
  hidden:
  - 256
  - 256
  critic_hidden:
  - 256
  - 256
  activation: relu
  squash: tanh
  share_encoder: false
  self_loops: true
  normalize_adjacency: false
  init_limit: 28.0
  init_plan: null
  init_std: 1.0
  state_independent_scale: false
  critic_time: false
  actor_base: false
algo:
  name: td3
  iterations: 100
  episodes_per_iteration: 2
  lr: 0.0003
  critic_lr: 0.0003
  anneal_lr: false
  max_grad_norm: 10.0
  gamma: 0.99
  reward_loc: -1.0
  reward_scale: 1.0
  buffer_size: 100000
  batch_size: 128
  updates_per_step: 1.0
  learning_starts: 160
  tau: 0.005
  policy_delay: 2
  policy_noise: 0.1
  noise_clip: 0.25
  exploration_sigma: 0.2
  exploration_sigma_end: 0.02
  exploration_anneal_frames: 144000
logger:
  eval_every: 10
  eval_jobs: 2
  checkpoint_every: 5
  progress: false
  backend: tensorboard
  csv: true
  select: tts_system
  select_initial: true
  select_margin: 1.0
experiment: td3_feedback
seed: 2
smoke: false
resume: auto
resume_with_changes: false
out_dir: ${hydra:runtime.output_dir}
