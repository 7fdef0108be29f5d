seed: 1
map:
  size_cells: 0
  resolution_m: 0.1
  crop: false
robot:
  radius_m: 0.18
  height_m: 0.5
  forward_step_m: 0.065
  turn_step_deg: 12.5
  actuation_noise: true
  forward_noise_std_m: 0.01
  turn_noise_std_deg: 1
camera:
  width: 96
  height: 96
  hfov_deg: 90
  max_range_m: 10
  mount_height_m: 0.5
sim:
  renderer: embree
  step_duration_s: 0.25
  physics_substeps: 10
  threads: 0
  depth_reach: mapping
mapping:
  range_m: 3.2
  floor_offset_m: 0.05
  head_offset_m: 0.08
  frontier_clearance_m: 0.2
  frontier_node_spacing_m: 0.4
  tile_size_cells: 32
planning:
  global_period_steps: 25
  controller_threshold_deg: 12.5
  obstacle_resistance: true
  fmm_epsilon: 0.001
  fmm_tau: 4
  fmm_lambda_o: 0.25
  replan_when_idle: true
  give_up_after_steps: 40
  frontier_max_distance_m: 10
  neural_model: ""
  neural_sample: false
  neural_sample_robot_cells: false
  neural_sample_temperature: 0.5
  ans_model: ""
  ans_decen_model: ""
episode:
  robots: 3
  spawn_radius_m: 3
  max_steps: 5000
  max_steps_large: 10000
  large_scene_m2: 300
  step_reward: -8e-04
  area_reward_per_m2: 0.005
  cycle_reward: 0
training:
  gamma: 0.99
  gae_lambda: 0.95
  time_discount: true
  clip: 0.2
  value_clip: 0.2
  epochs: 4
  minibatches: 12
  value_coef: 3
  entropy_coef: 1e-04
  actor_lr: 5e-04
  critic_lr: 2.5e-05
  adam_eps: 1e-05
  max_grad_norm: 0.5
  scenes: gibson-small:1001,gibson-small:1002,gibson-small:1003,gibson-middle:1001,gibson-middle:1002,gibson-middle:1003,gibson-large:1001,gibson-large:1002,gibson-large:1003
  environments: 4
  max_steps: 1500
  critic: light
  policy: neural
  actor_affinity: geodesic-residual
  actor_history: true
  updates: 120
  checkpoint_every: 5
  torch_threads: 1
  teacher: ""
  teacher_share: 1
log:
  level: info
