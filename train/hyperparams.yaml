# Hyperparameters per environment id and algorithm, read by `python -m train.train`.
#
# `defaults.<algo>` applies to every environment; an entry `<env id>.<algo>` overrides it key by key
# (a key's whole value is replaced: `policy_kwargs` or `normalize` are not merged).
# An environment id without an entry trains with the defaults; an algorithm without defaults is an error.
#
# Keys that are not arguments of the algorithm's constructor:
#   n_timesteps      total policy steps (SB3 timesteps) over all parallel copies (--timesteps overrides);
#                    with action_repeat k, each is k control steps of the environment
#   n_envs           parallel copies (SubprocVecEnv when > 1, else DummyVecEnv; --n-envs overrides)
#   policy           "auto" (MultiInputPolicy for a Dict observation space, else MlpPolicy) or an SB3 name
#   normalize        false, true, or VecNormalize keyword arguments (norm_obs, norm_reward, clip_obs, ...);
#                    its `gamma` is taken from the algorithm's
#   env_kwargs       keyword arguments for gymnasium.make
#   obs_keys         Dict observation keys the policy sees (null: all)
#   delta_keys       Dict observation keys whose per-step change is added as <key>_delta (null: none);
#                    a feed-forward policy then sees rates of change, e.g. the velocity in the goal vector
#   frame_stack      consecutive observations stacked for the policy (1: none)
#   action_repeat    environment steps per policy action, rewards summed (1: the control rate); the
#                    return still sums every step's reward, so it compares with full-rate policies
#   eval_freq        policy steps (all copies together) between seeded evaluations
#   n_eval_episodes  episodes per evaluation, seeds eval_seed, eval_seed + 1, ...
#   eval_seed        first evaluation seed (training uses --seed, evaluation seeds are kept apart from it)
#   checkpoint_freq  policy steps (all copies together) between checkpoints
# `learning_rate` and `clip_range` accept "lin_<value>": linear decay from <value> to 0 over training.
# `policy_kwargs.activation_fn` is a name: tanh, relu, elu, leaky_relu.

defaults:
  ppo:
    n_timesteps: 200000
    n_envs: 2
    policy: auto
    normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
    eval_freq: 10000
    n_eval_episodes: 10
    eval_seed: 1000
    checkpoint_freq: 50000
    learning_rate: 3.0e-4
    n_steps: 1024
    batch_size: 64
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
  sac:
    n_timesteps: 100000
    n_envs: 1
    policy: auto
    normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
    eval_freq: 10000
    n_eval_episodes: 10
    eval_seed: 1000
    checkpoint_freq: 50000
    learning_rate: 3.0e-4
    buffer_size: 300000
    learning_starts: 1000
    batch_size: 256
    tau: 0.005
    gamma: 0.99
    train_freq: 1
    gradient_steps: 1
    ent_coef: auto
    policy_kwargs: {net_arch: [256, 256], activation_fn: relu}
  a2c:
    n_timesteps: 200000
    n_envs: 2
    policy: auto
    normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
    eval_freq: 10000
    n_eval_episodes: 10
    eval_seed: 1000
    checkpoint_freq: 50000
    learning_rate: 7.0e-4
    n_steps: 8
    gamma: 0.99
    gae_lambda: 0.9
    ent_coef: 0.0
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
  td3:
    n_timesteps: 100000
    n_envs: 1
    policy: auto
    normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
    eval_freq: 10000
    n_eval_episodes: 10
    eval_seed: 1000
    checkpoint_freq: 50000
    learning_rate: 1.0e-3
    buffer_size: 300000
    learning_starts: 1000
    batch_size: 256
    gamma: 0.99
    train_freq: 1
    gradient_steps: 1
    policy_kwargs: {net_arch: [256, 256], activation_fn: relu}

# Gymnasium's pendulum: a quick check of the training stack (after the RL Baselines3 Zoo settings).
Pendulum-v1:
  ppo:
    n_timesteps: 100000
    n_envs: 2
    n_steps: 1024
    gamma: 0.9
    learning_rate: 1.0e-3
    use_sde: true
    sde_sample_freq: 4
    normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  sac:
    n_timesteps: 20000
    learning_rate: 1.0e-3
    normalize: false

# Corner hover with the quadrotor. Zero sticks already hold attitude and height (the stabilising
# board), but the horizontal motion is a lightly damped double integrator (drag pole 0.095 1/s,
# (5.2)): the start drift or any stick noise walks the vehicle into the walls 2 m away. The policy
# must learn position and velocity feedback. It sees the goal vector, its change per decision
# (the velocity, which no single observation holds) and the IMU, and decides at 10 Hz (5 control
# steps per action) so that the discount spans seconds of flight; a small initial action spread
# keeps early exploration from crashing every episode.
uav_envs/QuadHover-v0:
  ppo:
    n_timesteps: 100000
    n_envs: 2
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 10000
    n_steps: 512
    batch_size: 64
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  # SAC on the same observations and decision rate as the PPO entry above (goal, its change per
  # decision, IMU; 5 control steps per action). Not tuned. The defaults (256 x 256 networks,
  # batches of 256, a gradient step per decision) ran at 11 decisions/s on the shared 2-core
  # machine, and with 64 x 64 networks and batches of 128 still at 12-23 decisions/s (the gradient
  # steps dominate), so the entry also takes one gradient step every second decision (train_freq 2).
  # SB3's SAC already starts with a small action spread (log_std_init -3).
  sac:
    n_timesteps: 100000
    n_envs: 1
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 10000
    buffer_size: 100000
    learning_starts: 1000
    batch_size: 128
    train_freq: 2
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64], activation_fn: relu}

# Waypoint following with the quadrotor: the QuadHover-v0 settings unchanged (the goal vector points
# to the current waypoint). Not tuned; docs/training.md gives the budgets the grid ran.
# (SAC entries: the QuadHover-v0 SAC settings, for the same reason.)
uav_envs/QuadWaypoints-v0:
  ppo:
    n_timesteps: 100000
    n_envs: 2
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 25000
    n_steps: 512
    batch_size: 64
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  sac:
    n_timesteps: 100000
    n_envs: 1
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 25000
    buffer_size: 100000
    learning_starts: 1000
    batch_size: 128
    train_freq: 2
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64], activation_fn: relu}

# Corner hover with the coaxial helicopter: the quadrotor's hover settings. Raw-stick PPO and SAC
# do not learn this task at the grid's budgets, and no single change measured here fixes it; the
# settings stay those the grid ran. Why (measured on the registered environment, seeds 0-4):
# - The coaxial's sticks drive its servos and motors directly, the quadrotor's are its board's
#   references (the spec sheet). Zero sticks are not hover: the throttle is 0.046 below trim,
#   the helicopter sinks, lands within 3 s at about 0.85 m/s (under the 1 m/s crash limit) and
#   sits 0.9 m below the hover point until the time limit, a return of 29-34: the untrained
#   policy's evaluation return (28.6-31.1 in the grid). At trim the throttle holds height only
#   open loop (0.1 of throttle is about 1 m/s^2, against the quadrotor's 0.5 m/s climb rate) and
#   the start velocity drifts it into a wall or out of bounds (return -15 to -34 on 3 starts):
#   sitting on the floor pays more than hovering without feedback, so a policy must learn height
#   and position feedback together before leaving the floor pays.
# - 0.1 of aileron or elevator held from trim tilts it 0.076 rad in roll and 0.073 rad in pitch
#   together (the flapping couples the axes; the quadrotor 0.059 rad about one axis) and reaches
#   a wall in 2.2-2.9 s (quadrotor 2.8-4.5 s). Gaussian sticks of std 0.37 (log_std_init -1)
#   crash it in 1.1-3.2 s (quadrotor 1.7-7.1 s): every training episode crashes, and the first
#   updates move the mean off the floor into a crash (grid evaluations: 28.6-31.1 at step 0,
#   -46.9 to -48.6 at 7,500 decisions on the three seeds).
# - PPO, 8,192 decisions, seed 0, one change each, evaluated on seeds 2000-2004 every 2,000
#   decisions (runs/coax_diag): learning_rate 1e-4: -46.8 already at 2,000, -49.4 at the end.
#   log_std_init -2.3 (std 0.1): 30.4-31.2 until 6,000, -2.2 at the end; over 30,720 decisions
#   31.0, 28.8, -2.6, -26.0, 9.9 (every 7,500); seed 1: 28.6, 24.8, -2.7, -3.1, 7.9.
#   log_std_init -3.0: 30.5-31.8, 15.6 at the end. Std 0.1 with gamma 0.95: 28.2-31.5 (landed
#   throughout); with action_repeat 2 and gamma 0.996: 16.1 at step 0, -47.6 at the end. Sticks
#   centred on the trim (a diagnostic action wrapper, std 0.1): -44.2 at step 0, -46.4 at the
#   end. The exploration either crashes every episode or stays landed: no run rose above what
#   landing pays (the best evaluations, 31.5-31.8, are within the landed 29-34). SAC with
#   ent_coef auto_0.01: -50.1 at step 0, -47.0 at 8,000 decisions, every evaluation episode a
#   crash, as in the grid.
# What the coaxial lacks against the quadrotor is the loop below the sticks that the quadrotor's
# board closes. The velocity-command cells close it (`wrapped-oracle`: 46.5 at step 0 through
# OracleVelocityCommand). An attitude and climb-rate command for the coaxial does not exist; a
# quick one on the section 4.5 inner loop (diagnostic: references 0.3 rad, 5.5 m/s and 3.4 rad/s
# per unit stick, the true climb rate; the settings above) scored -46.6, -46.3, -47.2, -45.5,
# -41.9 over 30,720 decisions (every 7,500; episodes 5.3 s -> 8.7 s long): best at the end, but
# every evaluation episode still crashes; its zero command reaches a wall or the bounds in
# 5.2-6.1 s (a 0.015 rad pitch offset at 1 s on seed 0), where the quadrotor's hovers 30 s.
uav_envs/CoaxialHover-v0:
  ppo:
    n_timesteps: 100000
    n_envs: 2
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 10000
    n_steps: 512
    batch_size: 64
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  sac:
    n_timesteps: 100000
    n_envs: 1
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 10000
    buffer_size: 100000
    learning_starts: 1000
    batch_size: 128
    train_freq: 2
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64], activation_fn: relu}

# Waypoint following with the coaxial helicopter: the QuadWaypoints-v0 settings (goal vector to the
# current waypoint, its change per decision, IMU; 10 Hz decisions), as CoaxialHover-v0 copies
# QuadHover-v0. Not tuned.
uav_envs/CoaxialWaypoints-v0:
  ppo:
    n_timesteps: 100000
    n_envs: 2
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 25000
    n_steps: 512
    batch_size: 64
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  sac:
    n_timesteps: 100000
    n_envs: 1
    obs_keys: [goal, imu]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 25000
    buffer_size: 100000
    learning_starts: 1000
    batch_size: 128
    train_freq: 2
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64], activation_fn: relu}

# Wall following (quadrotor and coaxial). There is no goal entry: the wall is only in the laser
# scan. The policy sees the scan through LaserFeatures (baselines.wrappers.laser_features) instead
# of its 1081 beams: the nearest return in each of 36 sectors of 7.5 degrees (the clearances) and
# the two longest fitted lines (angle, distance, length: the wall beside it, as the thesis's wall
# follower takes it, section 4.7), with their mask; beside them the IMU and the barometer (the
# height), at 10 Hz. Otherwise the QuadHover-v0 settings. Not tuned. The registered episode is 240 s
# (12000 control steps, 2400 decisions): the grid trains and scores on the first 60 s (env_kwargs
# max_episode_steps in train/experiments.yaml).
uav_envs/QuadWallFollow-v0:
  ppo: &wallfollow_ppo
    n_timesteps: 100000
    n_envs: 2
    observation: [{wrapper: LaserFeatures, kwargs: {n_sectors: 36, k_lines: 2}}]
    obs_keys: [imu, baro, laser_sectors, laser_lines, laser_lines_mask]
    delta_keys: null
    action_repeat: 5
    eval_freq: 25000
    n_steps: 512
    batch_size: 64
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  sac: &wallfollow_sac
    n_timesteps: 100000
    n_envs: 1
    observation: [{wrapper: LaserFeatures, kwargs: {n_sectors: 36, k_lines: 2}}]
    obs_keys: [imu, baro, laser_sectors, laser_lines, laser_lines_mask]
    delta_keys: null
    action_repeat: 5
    eval_freq: 25000
    buffer_size: 100000
    learning_starts: 1000
    batch_size: 128
    train_freq: 2
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64], activation_fn: relu}
uav_envs/CoaxialWallFollow-v0:
  ppo: *wallfollow_ppo
  sac: *wallfollow_sac

# Navigation to a goal in another room of a plan drawn at every reset (quadrotor and coaxial). The
# goal vector alone flies into the first wall between, so the policy also sees the clearances of
# LaserFeatures (the nearest return in each of 36 sectors of the scan: 1081 beams on the
# quadrotor, 683 on the coaxial's URG-04LX) beside the goal, its change per decision and the IMU,
# at 10 Hz. Otherwise the QuadHover-v0 settings. Not tuned.
uav_envs/QuadNavigate-v0:
  ppo: &navigate_ppo
    n_timesteps: 100000
    n_envs: 2
    observation: [{wrapper: LaserFeatures, kwargs: {n_sectors: 36}}]
    obs_keys: [goal, imu, laser_sectors]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 25000
    n_steps: 512
    batch_size: 64
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  sac: &navigate_sac
    n_timesteps: 100000
    n_envs: 1
    observation: [{wrapper: LaserFeatures, kwargs: {n_sectors: 36}}]
    obs_keys: [goal, imu, laser_sectors]
    delta_keys: [goal]
    action_repeat: 5
    eval_freq: 25000
    buffer_size: 100000
    learning_starts: 1000
    batch_size: 128
    train_freq: 2
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64], activation_fn: relu}
uav_envs/CoaxialNavigate-v0:
  ppo: *navigate_ppo
  sac: *navigate_sac
