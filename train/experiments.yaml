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
# Generated furnished corners (uav_envs.maps.generator.generate_furnished_corner(p)) written to
# dir/furnished_corner_<p>.yaml by `run`, `table` and `plans` where missing: 10-13 for training,
# 0-4 for scoring on plans no training copy flew.
furnished_corners: {dir: runs/plans, seeds: [0, 1, 2, 3, 4, 10, 11, 12, 13]}
variants:
  # raw: the environment's sticks (always defined)
  # wrapped: the policy outputs a velocity reference and a yaw rate (at most 0.5 m/s), flown by the
  # thesis's outer loop on the corner-hover agents' sensor-only estimate (laser wall fits, IMU,
  # barometer), never on the true state.
  wrapped:
    command: {wrapper: EstimatedVelocityCommand, kwargs: {state: corner, max_speed: 0.5}}
  # generated: raw sticks, the laser scan added to the observation, four copies on four generated
  # furnished corners (the generalisation experiment below).
  generated:
    set:
      obs_keys: [goal, imu, laser]
      n_envs: 4
      n_steps: 256
      plans: [runs/plans/furnished_corner_10.yaml, runs/plans/furnished_corner_11.yaml,
              runs/plans/furnished_corner_12.yaml, runs/plans/furnished_corner_13.yaml]
experiments:
  - env: uav_envs/QuadHover-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped]
    timesteps: {raw: {ppo: 30000, sac: 15000}, wrapped: {ppo: 20000, sac: 15000}}
    classical: [quadrotor-hover-oracle, quadrotor-hover-sensors]
  - env: uav_envs/QuadWaypoints-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw]
    timesteps: {ppo: 30000, sac: 15000}
    classical: [quadrotor-waypoints-oracle]
  - env: uav_envs/CoaxialHover-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw]
    timesteps: {ppo: 30000, sac: 15000}
    classical: [coaxial-hover-oracle, coaxial-hover-sensors]
  # Generalisation: one PPO whose four training copies fly four generated furnished corners
  # (uav_envs.maps.generator.generate_furnished_corner(p), p = 10-13, written by
  # `python -m train.experiments plans`), with the laser scan in its observation, scored on the
  # packaged corner, on its four training corners and on five generated corners no copy flew
  # (p = 0-4), beside the classical agents.
  - env: uav_envs/QuadHover-v0
    algos: [ppo]
    seeds: [0]
    variants: [generated]
    timesteps: 30000
    classical: [quadrotor-hover-oracle, quadrotor-hover-sensors]
    eval_sets:
      - {label: packaged-corner}
      - label: training-generated
        episodes: 2
        plans: [runs/plans/furnished_corner_10.yaml, runs/plans/furnished_corner_11.yaml,
                runs/plans/furnished_corner_12.yaml, runs/plans/furnished_corner_13.yaml]
      - label: unseen-generated
        episodes: 2
        plans: [runs/plans/furnished_corner_0.yaml, runs/plans/furnished_corner_1.yaml,
                runs/plans/furnished_corner_2.yaml, runs/plans/furnished_corner_3.yaml,
                runs/plans/furnished_corner_4.yaml]
