# comap's default configuration: the paper's values (NeuralCoMapping, CVPR 2022,
# section 5.1; "code" marks values from the authors' implementation).
# Any key may be left out (it keeps this default); unknown keys are errors.
# Override single keys on a command line with section.key=value.
seed: 1
map:                        # 10 cm cells
  size_cells: 0             # 0: fit the scene (the paper's 480 x 480 = 48 x 48 m when it fits, else the
                            # scene's width x height, at most 2048 a side); N: an N x N map
  resolution_m: 0.1
  crop: false               # a floor plan larger than the map keeps its centre (480 x 480 when size_cells is 0)
robot:                      # TurtleBot-like disc
  radius_m: 0.18
  height_m: 0.5
  forward_step_m: 0.065     # move_forward
  turn_step_deg: 12.5       # turn_left / turn_right
  actuation_noise: true     # Gaussian noise; the std values are comap's own
  forward_noise_std_m: 0.01
  turn_noise_std_deg: 1
camera:                     # code: 90 deg HFOV, 96 x 96
  width: 96
  height: 96
  hfov_deg: 90
  max_range_m: 10
  mount_height_m: 0.5
sim:                        # comap's Bullet simulator
  renderer: embree          # depth backend: embree, or bullet (plain rayTest)
  step_duration_s: 0.25
  physics_substeps: 10
  threads: 0                # rendering threads; 0 = every core
  depth_reach: mapping      # rays traced as far as the mapper reads (mapping.range_m, up to its obstacle
                            # band's top): the same map for less work; camera: to camera.max_range_m
mapping:
  range_m: 3.2              # code: depth beyond 3.2 m is not mapped
  floor_offset_m: 0.05      # code: obstacles start 5 cm above the floor
  head_offset_m: 0.08       # code: ... and end 8 cm above the robot's head
  frontier_clearance_m: 0.2 # code: frontier cells within 20 cm of obstacles dropped
  frontier_node_spacing_m: 0.4  # code: one frontier node per 40 cm cell
  tile_size_cells: 32       # map updates on the wire
planning:
  global_period_steps: 25   # a global plan every 25 steps
  controller_threshold_deg: 12.5  # lambda_a
  obstacle_resistance: true # eq. 7
  fmm_epsilon: 0.001
  fmm_tau: 4
  fmm_lambda_o: 0.25
  replan_when_idle: true    # comap: plan early when a robot arrives (paper: false)
  give_up_after_steps: 40   # comap: give up a goal not approached for 40 steps (paper: 0, never)
  frontier_max_distance_m: 10     # code: the neural planner masks farther frontiers; no classic planner does
  neural_model: ""          # the neural planner's model file; "": the shipped models/neuralcomapping.pt
  neural_sample: false      # sample the policy (the authors' evaluation) instead of the linear assignment
  neural_sample_robot_cells: true  # sampled goals (training too) may be robot cells, as the authors'; false: frontier nodes only
  neural_sample_temperature: 1     # sampled goals (training too): the logits divided by it; 1: the authors'
  ans_model: ""             # ans-cen's model file; "": the shipped models/ans-cen.pt
  ans_decen_model: ""       # ans-decen's model file; "": the shipped models/ans-decen.pt
episode:
  robots: 3
  spawn_radius_m: 3         # lambda_r
  max_steps: 5000
  max_steps_large: 10000    # scenes larger than large_scene_m2
  large_scene_m2: 300
  # The reward of a decision, for the period since the one before (the
  # learning environment): area_reward_per_m2 x new m2 + step_reward x steps
  # + cycle_reward. Paper's text as here; the authors' code: step_reward 0,
  # cycle_reward -0.02.
  step_reward: -0.015
  area_reward_per_m2: 0.005 # lambda_c
  cycle_reward: 0
training:                   # PPO, the authors' numbers
  gamma: 0.99
  gae_lambda: 0.95
  time_discount: false      # true: gamma per planning period of time, not per decision
  clip: 0.2                 # of the ratio
  value_clip: 0.2           # of the value around its old estimate, in return units (0: unclipped)
  epochs: 4
  minibatches: 12
  value_coef: 3
  entropy_coef: 0.0001
  actor_lr: 0.0005
  critic_lr: 0.000025
  adam_eps: 0.00001
  max_grad_norm: 0.5        # actor and critic each
  # comap's: what a training run does (comap train)
  scenes: "gibson-small:1001,gibson-small:1002,gibson-small:1003,gibson-middle:1001,gibson-middle:1002,gibson-middle:1003,gibson-large:1001,gibson-large:1002,gibson-large:1003"
  environments: 4           # episodes side by side per update
  max_steps: 1500           # a training episode's horizon (0: the paper's); cut episodes bootstrap from the critic
  policy: neural            # what is trained: neural (the method), ans-cen or ans-decen (the ANS baselines' CNN)
  critic: light             # light (152k parameters) or authors (3.0M, the privileged CNN)
  actor_affinity: learned   # the method; the ablations of Table 4: geodesic, node-correlation; comap's geodesic-residual
  actor_history: true       # false: the ablation without history node sets
  updates: 1000             # a run (or a resumed one) stops after this many updates
  checkpoint_every: 5       # updates between checkpoints
  torch_threads: 0          # libtorch's threads in the update; 0: one per core
  teacher: ""               # a planner name (coscan): imitate its choices instead of PPO; "": PPO
  teacher_share: 1          # with a teacher: the share of decisions it acts on (the others: the actor's sample)
log:
  level: info               # trace, debug, info, warn, error, off
