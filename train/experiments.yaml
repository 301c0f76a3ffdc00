# The experiment grid of docs/training.md ("Experiment grid"), read by `python -m train.experiments`.
#
# Every run is `python -m train.train --env ENV --algo ALGO --seed SEED --timesteps BUDGET` with the
# `training` options and the variant's command wrapper, written to ROOT/<env>/<variant>/<algo>_s<seed>.
# Budgets are policy decisions (SB3 timesteps; the hover and waypoint entries of
# train/hyperparams.yaml decide every 5 control steps, so 30000 decisions are 150000 control steps).
# The training's seeded evaluations (eval_seed 2000 on) choose the best model; the table scores it on
# the classical agents' seeds (evaluation.seed 1000 on), which training never evaluates on.
root: runs/grid
training:
  eval_freq: 7500
  eval_episodes: 5
  eval_seed: 2000
  checkpoint_freq: 0
evaluation:
  episodes: 10
  seed: 1000
variants:
  # raw: the environment's sticks (always defined)
  # wrapped: the policy outputs a velocity reference and a yaw rate (at most 0.5 m/s), flown by the
  # thesis's outer loop on the corner-hover agents' sensor-only estimate (laser wall fits, IMU,
  # barometer), never on the true state.
  wrapped:
    command: {wrapper: EstimatedVelocityCommand, kwargs: {state: corner, max_speed: 0.5}}
experiments:
  - env: uav_envs/QuadHover-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped]
    timesteps: {raw: 30000, wrapped: 20000}
    classical: [quadrotor-hover-oracle, quadrotor-hover-sensors]
  - env: uav_envs/QuadWaypoints-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw]
    timesteps: 30000
    classical: [quadrotor-waypoints-oracle]
  - env: uav_envs/CoaxialHover-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw]
    timesteps: 30000
    classical: [coaxial-hover-oracle, coaxial-hover-sensors]
