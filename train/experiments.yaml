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
  # wrapped-map: the velocity reference and yaw rate of `wrapped`, in the heading frame (the frame
  # of the goal entry: forward, right), flown on the sensor-only Navigate agents' estimate
  # (known-map localization on the episode's plan, IMU, barometer), started at the plan's first
  # start point. For the tasks whose start is perturbed by less than the localizer's gates (0.3 m):
  # waypoints (0.2 m), wall following (0.2 m) and Navigate (none). The corner estimator of
  # `wrapped` needs a corner task and refuses them.
  wrapped-map:
    command: {wrapper: EstimatedVelocityCommand, kwargs: {state: map, max_speed: 0.5, frame: heading}}
  # wrapped-oracle: `wrapped` flown on the true state (OracleVelocityCommand). Chosen for
  # CoaxialHover-v0 while the corner wrapper built a weaker estimator than the hover agents' (before
  # 076e5c5: from the perturbed start a zero command crashed on seeds 0, 2, 4, 5 and 7 of 0-7); the
  # corner wrapper now flies the agents' estimator and turns to the corner first (0 of 20 crashes,
  # docs/wrappers.md), so CoaxialHover-v0 has the sensor-only `wrapped` cell too.
  wrapped-oracle:
    command: {wrapper: OracleVelocityCommand, kwargs: {max_speed: 0.5}}
  # generated-wrapped: the generalisation experiment through the `wrapped` command (sensor-only
  # corner estimate), four copies on four generated corners; the policy sees the goal, its change,
  # the IMU and, instead of the 1081 beams the `generated` run could not learn from, the scan's
  # nearest return in each of 36 sectors (LaserFeatures): what of the plan (furniture, walls) it
  # sees is 36 numbers.
  # The command is in the heading frame (forward, right), the frame of the goal entry: the generated
  # rooms face any of four directions, so a north-east command would need a different map from the
  # goal to the command on each plan (the first runs, in north-east, lost return while training on
  # all of them; runs/grid_gen_ned, docs/training.md).
  generated-wrapped:
    command: {wrapper: EstimatedVelocityCommand, kwargs: {state: corner, max_speed: 0.5, frame: heading}}
    set:
      observation: [{wrapper: LaserFeatures, kwargs: {n_sectors: 36}}]
      obs_keys: [goal, imu, laser_sectors]
      n_envs: 4
      n_steps: 256
      plans: [runs/plans/furnished_corner_10.yaml, runs/plans/furnished_corner_11.yaml,
              runs/plans/furnished_corner_12.yaml, runs/plans/furnished_corner_13.yaml]
  # generated-oracle: the same on the true state (OracleVelocityCommand), which separates what the
  # policy generalises from what the estimator does. (The corner estimate on the generated corners
  # drifted before 076e5c5; now it is within 0.007 m median; on furnished_corner_11, where a cabinet
  # in front of the wall took the wall's fix, since the visibility rule of 945bab5.)
  generated-oracle: &generated-oracle
    command: {wrapper: OracleVelocityCommand, kwargs: {max_speed: 0.5, frame: heading}}
    set:
      observation: [{wrapper: LaserFeatures, kwargs: {n_sectors: 36}}]
      obs_keys: [goal, imu, laser_sectors]
      n_envs: 4
      n_steps: 256
      plans: [runs/plans/furnished_corner_10.yaml, runs/plans/furnished_corner_11.yaml,
              runs/plans/furnished_corner_12.yaml, runs/plans/furnished_corner_13.yaml]
  # generated-oracle-100k: `generated-oracle` as it is, the run of the experiment below with five
  # times the budget: the 36 sectors give the policy a view of the plan, and at 20000 decisions
  # none of the `generated-oracle` runs learnt the seen corners, so their drop could not be read.
  generated-oracle-100k: *generated-oracle
  # generated-goal: the generalisation experiment on the true state without the laser: the policy
  # sees the goal, its change and the IMU (the `wrapped` hover cell's observation), commands in the
  # heading frame, four copies on the generated corners 10-13. The goal entry is plan-independent,
  # so what differs between seen and unseen corners is the room: its walls and furniture, which
  # the policy can only meet.
  generated-goal:
    command: {wrapper: OracleVelocityCommand, kwargs: {max_speed: 0.5, frame: heading}}
    set:
      obs_keys: [goal, imu]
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
  # The remaining tasks of both airframes, raw sticks and through the command wrappers (added
  # after the three experiments above; budgets and expected times: docs/training.md).
  - env: uav_envs/QuadWaypoints-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [wrapped-map]
    timesteps: {ppo: 20000, sac: 15000}
    classical: [quadrotor-waypoints-oracle]
  - env: uav_envs/CoaxialHover-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [wrapped-oracle, wrapped]
    timesteps: {ppo: 20000, sac: 15000}
    classical: [coaxial-hover-oracle, coaxial-hover-sensors]
  - env: uav_envs/CoaxialWaypoints-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped-map]
    timesteps: {raw: {ppo: 30000, sac: 15000}, wrapped-map: {ppo: 20000, sac: 15000}}
    classical: [coaxial-waypoints-oracle]
  # Wall following: trained and scored on the first 60 s of the 240 s loop (max_episode_steps 3000
  # control steps, 600 decisions), which a run of this size can fly; success (the whole loop) is
  # out of reach in 60 s, so compare the error, collisions and return.
  - env: uav_envs/QuadWallFollow-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped-map]
    timesteps: {raw: {ppo: 30000, sac: 15000}, wrapped-map: {ppo: 20000, sac: 15000}}
    env_kwargs: {max_episode_steps: 3000}
    classical: [quadrotor-wallfollow-sensors]
    eval_sets:
      - {label: first-60s, episodes: 5}
  - env: uav_envs/CoaxialWallFollow-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped-map]
    timesteps: {raw: {ppo: 30000, sac: 15000}, wrapped-map: {ppo: 20000, sac: 15000}}
    env_kwargs: {max_episode_steps: 3000}
    classical: [coaxial-wallfollow-sensors]
    eval_sets:
      - {label: first-60s, episodes: 5}
  - env: uav_envs/QuadNavigate-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped-map]
    timesteps: {raw: {ppo: 30000, sac: 15000}, wrapped-map: {ppo: 20000, sac: 15000}}
    classical: [quadrotor-navigate-oracle, quadrotor-navigate-sensors]
  - env: uav_envs/CoaxialNavigate-v0
    algos: [ppo, sac]
    seeds: [0, 1, 2]
    variants: [raw, wrapped-map]
    timesteps: {raw: {ppo: 30000, sac: 15000}, wrapped-map: {ppo: 20000, sac: 15000}}
    classical: [coaxial-navigate-oracle, coaxial-navigate-sensors]
  # Generalisation through the wrappers: one PPO per seed and variant on the generated corners
  # 10-13 through the velocity command (on the sensor-only corner estimate, and on the true state),
  # scored as the `generated` run is.
  - env: uav_envs/QuadHover-v0
    algos: [ppo]
    seeds: [0, 1, 2]
    variants: [generated-goal]
    timesteps: 20000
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
  # The two plan-aware variants at 20000 decisions: seed 0 each. Neither learnt its training
  # corners (docs/training.md, Generalisation), so their further seeds went to one run of five
  # times the budget instead (generated-oracle-100k, the last experiment).
  - env: uav_envs/QuadHover-v0
    algos: [ppo]
    seeds: [0]
    variants: [generated-wrapped, generated-oracle]
    timesteps: 20000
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
  # The drop of a policy that sees the plan: `generated-oracle` (the goal, its change, the IMU and
  # the scan's 36 sector minima) at 100000 decisions, one seed, scored as the runs above.
  - env: uav_envs/QuadHover-v0
    algos: [ppo]
    seeds: [0]
    variants: [generated-oracle-100k]
    timesteps: 100000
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
