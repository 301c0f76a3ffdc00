"""Training through the observation wrappers (``observation``, ``--observation``), replayed by ``sb3:``.

Two 64-decision PPO runs of ``python -m train.train`` (its ``main``), both through
:class:`~baselines.wrappers.CornerEstimatedState` and :class:`~baselines.wrappers.LaserFeatures`
with an action repeat of 2, a key filter and a delta: on ``QuadHover-v0`` through the
sensor-only velocity command as well (the wrappers given on the command line), and on
``CoaxialHover-v0`` on raw sticks (the wrappers given in the hyperparameter file). Each run
folder is loaded as ``uav-evaluate``'s ``sb3:`` agent on the raw environment; beside it the
training stack (the wrappers built from ``config.yaml``) is stepped with the loaded model's
``predict`` on the observations normalised by the saved statistics. The two flights must stay
identical. A replay that moves the observation wrappers above the action repeat (so that the
estimator sees the decision steps only) must fly otherwise, and one that omits or swaps a wrapper
must be refused: the comparison would catch either.

The off-policy algorithms (SAC, TD3) train through the same stack on ``QuadHover-v0`` (the
command wrapper and both observation wrappers, given on the command line): a 64-decision run
with 16 decisions before learning starts, so 48 gradient steps on batches drawn from the
``Dict`` replay buffer with the ``VecNormalize`` statistics, then the same replay comparison.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents import AgentError, make_agent, run_agent_step
from baselines.agents.sb3 import SB3Agent, load_sb3_agent, observation_setting, observation_wrap
from baselines.agents.sb3 import observation_wrappers as build_observation
from baselines.wrappers import CornerEstimatedState, EstimatedVelocityCommand, LaserFeatures
from train.config import DEFAULT_HYPERPARAMS, load_hyperparams, resolve
from train.envs import EnvSettings, load_vecnormalize
from train.evaluate_policy import load_policy, run_episodes, run_model_episodes, settings_for
from train.train import main

QUAD, COAX = "uav_envs/QuadHover-v0", "uav_envs/CoaxialHover-v0"
REPEAT = 2
QUAD_OBSERVATION = [
    {"wrapper": "CornerEstimatedState", "kwargs": {}},
    {"wrapper": "LaserFeatures", "kwargs": {"n_sectors": 18, "k_lines": 2}},
]
COAX_OBSERVATION = [
    {"wrapper": "CornerEstimatedState", "kwargs": {}},
    {"wrapper": "LaserFeatures", "kwargs": {"n_sectors": 12}},
]


#: Decisions of the off-policy runs before their first gradient step (SB3's ``learning_starts``).
LEARNING_STARTS = 16
#: The algorithm arguments of the tiny runs: one PPO update of 32 decisions; for SAC and TD3 a
#: gradient step per decision after ``LEARNING_STARTS`` on batches of 16, small networks.
TINY = {
    "ppo": {"n_steps": 32, "batch_size": 16, "n_epochs": 1},
    **{
        algo: {
            "learning_starts": LEARNING_STARTS,
            "batch_size": 16,
            "buffer_size": 256,
            "train_freq": 1,
            "gradient_steps": 1,
            "policy_kwargs": {"net_arch": [64, 64], "activation_fn": "relu"},
        }
        for algo in ("sac", "td3")
    },
}
QUAD_OBS_KEYS = ["estimate", "laser_sectors", "laser_lines", "laser_lines_mask", "imu"]
QUAD_OPTIONS = [
    "--command", "EstimatedVelocityCommand", "--command-kwargs", '{"state": "corner", "max_speed": 0.5}',
    "--observation", "CornerEstimatedState,LaserFeatures",
    "--observation-kwargs", '{"LaserFeatures": {"n_sectors": 18, "k_lines": 2}}',
]  # fmt: skip


def _hyperparams(tmp: Path, env_id: str, algo: str = "ppo", **extra: Any) -> Path:
    """The packaged file with a tiny ``algo`` entry for ``env_id`` (64 decisions, 60-step episodes)."""
    hp = load_hyperparams(DEFAULT_HYPERPARAMS)
    entry = {
        "n_timesteps": 64,
        "n_envs": 1,
        **TINY[algo],
        "obs_keys": ["estimate", "laser_sectors", "imu"],
        "delta_keys": ["estimate"],
        "action_repeat": REPEAT,
        "env_kwargs": {"max_episode_steps": 60},
        "eval_freq": 0,
        "checkpoint_freq": 0,
        **extra,
    }
    hp[env_id] = {algo: entry}
    path = tmp / f"hp_{env_id.split('/')[-1]}_{algo}.yaml"
    path.write_text(yaml.safe_dump(hp))
    return path


@pytest.fixture(scope="module")
def quad_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """QuadHover: the wrappers on the command line, through the corner-closed velocity command."""
    return _quad_main(tmp_path_factory, "ppo")


def _quad_main(tmp_path_factory: pytest.TempPathFactory, algo: str) -> Path:
    tmp = tmp_path_factory.mktemp(f"observation_quad_{algo}")
    hp = _hyperparams(tmp, QUAD, algo, obs_keys=QUAD_OBS_KEYS)
    code = main(
        ["--env", QUAD, "--algo", algo, "--hyperparams", str(hp), "--out", str(tmp / "run"),
         *QUAD_OPTIONS, "--no-progress", "-v", "0"]
    )  # fmt: skip
    assert code == 0
    return tmp / "run"


@pytest.fixture(scope="module", params=["sac", "td3"])
def offpolicy_run(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[str, Path]:
    """QuadHover through the same command and observation wrappers, trained by SAC or TD3."""
    algo: str = request.param
    return algo, _quad_main(tmp_path_factory, algo)


@pytest.fixture(scope="module")
def coax_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """CoaxialHover: the wrappers from the hyperparameter file's observation key, raw sticks."""
    tmp = tmp_path_factory.mktemp("observation_coax")
    hp = _hyperparams(tmp, COAX, observation=COAX_OBSERVATION)
    code = main(
        ["--env", COAX, "--algo", "ppo", "--hyperparams", str(hp), "--out", str(tmp / "run"),
         "--no-progress", "-v", "0"]
    )  # fmt: skip
    assert code == 0
    return tmp / "run"


def _recorded(run: Path) -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load((run / "config.yaml").read_text())
    return data


def test_config_records_the_observation_wrappers(quad_run: Path, coax_run: Path) -> None:
    quad, coax = _recorded(quad_run), _recorded(coax_run)
    assert quad["observation"] == QUAD_OBSERVATION
    assert quad["command"] == {
        "wrapper": "EstimatedVelocityCommand",
        "kwargs": {"state": "corner", "max_speed": 0.5},
    }
    assert "--observation CornerEstimatedState,LaserFeatures" in quad["command_line"]
    assert coax["observation"] == COAX_OBSERVATION and coax["command"] is None
    # Round trip: config.yaml -> settings -> YAML -> settings, and the file's key -> RunConfig.
    settings = EnvSettings.from_mapping(quad)
    assert settings.observation == tuple(QUAD_OBSERVATION)
    again = yaml.safe_load(yaml.safe_dump({"env_id": QUAD, "observation": list(settings.observation or ())}))
    assert EnvSettings.from_mapping(again).observation == settings.observation
    hp = load_hyperparams(_hyperparams(coax_run.parent, COAX, observation=COAX_OBSERVATION))
    assert resolve(COAX, "ppo", hp).env_settings() == EnvSettings.from_mapping(coax)


def _fly_both(
    run: Path, env_id: str, agent: SB3Agent | None = None, seed: int = 11, algo: str = "ppo"
) -> list[bool]:
    """Fly the sb3: agent and the training stack side by side; per decision, whether they agree.

    Returns:
        One flag per decision: the agent's action equals ``model.predict`` on the stack's
        observation and the true positions are identical.
    """
    from train.config import algorithm_classes

    settings = EnvSettings.from_mapping(_recorded(run))
    raw = gymnasium.make(env_id, **settings.env_kwargs)
    if agent is None:
        agent = make_agent(f"sb3:{run / 'final_model.zip'}", raw, algo=algo)  # type: ignore[assignment]
    assert agent is not None
    stack = settings.make()
    model = algorithm_classes()[algo].load(run / "final_model.zip", device="cpu")
    stats = load_vecnormalize(run / "final_model_vecnormalize.pkl", stack.observation_space)
    obs, info = raw.reset(seed=seed)
    agent.reset(seed=seed)
    s_obs, _ = stack.reset(seed=seed)
    same, actions = [], []
    for _ in range(25):
        action, _ = model.predict(stats.normalize_obs(s_obs), deterministic=True)
        actions.append(action)
        s_obs, _, s_term, s_trunc, s_info = stack.step(action)
        for _ in range(REPEAT):
            obs, _, term, trunc, info = raw.step(run_agent_step(agent, obs, info))
            if term or trunc:
                break
        same.append(
            bool(np.array_equal(agent._action, np.asarray(action, np.float64)))  # type: ignore[attr-defined]
            and bool(np.array_equal(info["state"]["position"], s_info["state"]["position"]))
            and (term, trunc) == (s_term, s_trunc)
        )
        if term or trunc or s_term or s_trunc:
            break
    assert len(same) >= 10, "the episode ended before 10 decisions"
    assert np.ptp(np.array(actions), axis=0).max() > 0.0  # the policy does act
    raw.close()
    stack.close()
    return same


@pytest.mark.parametrize("which", ["quad", "coax"])
def test_sb3_agent_flies_as_the_training_stack(which: str, request: pytest.FixtureRequest) -> None:
    run: Path = request.getfixturevalue(f"{which}_run")
    env_id = QUAD if which == "quad" else COAX
    settings = EnvSettings.from_mapping(_recorded(run))
    raw = gymnasium.make(env_id, **settings.env_kwargs)
    agent = make_agent(f"sb3:{run / 'final_model.zip'}", raw, algo="ppo")
    assert isinstance(agent, SB3Agent) and agent.step_pipeline is not None
    # The replay's per-step stack: LaserFeatures on CornerEstimatedState on the replayed raw env.
    assert isinstance(agent.step_pipeline, LaserFeatures)
    assert isinstance(agent.step_pipeline.env, CornerEstimatedState)
    assert agent.step_pipeline.env.env is agent.step_replay
    assert (agent.command is not None) == (which == "quad")
    if which == "quad":
        assert isinstance(agent.command, EstimatedVelocityCommand)
    # Estimate, scan summary and IMU come from the sensors: the agent gets no goal and no state
    # (run_agent_step hands it the sensor entries and a SensorInfoView).
    assert agent.measures == "sensors"
    assert all(_fly_both(run, env_id))
    raw.close()


def test_offpolicy_runs_learn_through_the_wrappers(offpolicy_run: tuple[str, Path]) -> None:
    """SAC and TD3 through the command and observation wrappers: the run's record and its updates."""
    from train.config import algorithm_classes

    algo, run = offpolicy_run
    recorded = _recorded(run)
    assert recorded["algo"] == algo and recorded["observation"] == QUAD_OBSERVATION
    assert recorded["command"]["wrapper"] == "EstimatedVelocityCommand"
    assert recorded["algo_kwargs"]["learning_starts"] == LEARNING_STARTS
    model = algorithm_classes()[algo].load(run / "final_model.zip", device="cpu")
    # One gradient step per decision after learning_starts (train_freq 1, gradient_steps 1).
    assert (model.num_timesteps, model._n_updates) == (64, 64 - LEARNING_STARTS)
    # The policy acts in the command wrapper's space (velocity references and a yaw rate) and sees
    # the filtered keys and the estimate's delta.
    command = EstimatedVelocityCommand(gymnasium.make(QUAD), state="corner", max_speed=0.5)
    assert model.action_space == command.action_space
    assert sorted(model.observation_space.spaces) == sorted([*QUAD_OBS_KEYS, "estimate_delta"])
    assert (run / "final_model_vecnormalize.pkl").is_file()


def test_offpolicy_sb3_agent_flies_as_the_training_stack(offpolicy_run: tuple[str, Path]) -> None:
    algo, run = offpolicy_run
    settings = EnvSettings.from_mapping(_recorded(run))
    raw = gymnasium.make(QUAD, **settings.env_kwargs)
    agent = make_agent(f"sb3:{run / 'final_model.zip'}", raw, algo=algo)
    assert isinstance(agent, SB3Agent) and isinstance(agent.command, EstimatedVelocityCommand)
    assert isinstance(agent.step_pipeline, LaserFeatures)
    assert isinstance(agent.step_pipeline.env, CornerEstimatedState)
    assert agent.measures == "sensors" and agent.normalizer is not None
    assert all(_fly_both(run, QUAD, algo=algo))
    # The file's algorithm and --algo must agree: another one is refused, naming --algo.
    other = "td3" if algo == "sac" else "sac"
    with pytest.raises(AgentError, match=rf"cannot load .* as a {other} model .*check --algo"):
        make_agent(f"sb3:{run / 'final_model.zip'}", raw, algo=other)
    raw.close()


def test_offpolicy_evaluate_policy_replays_the_run(offpolicy_run: tuple[str, Path]) -> None:
    """train.evaluate_policy detects SAC or TD3 from the file and replays the run as its own loop."""
    from train.evaluate_policy import detect_algo

    algo, run = offpolicy_run
    model = run / "final_model.zip"
    assert detect_algo(model) == algo
    settings = settings_for(QUAD, model)
    wrapped = settings.make()
    reference = run_episodes(wrapped, load_policy(model, wrapped), [4])
    wrapped.close()
    ours = run_model_episodes(settings, model, [4])
    assert [r.length for r in ours] == [r.length for r in reference]
    assert ours[0].episode_return == pytest.approx(reference[0].episode_return, rel=1e-12, abs=1e-12)
    assert ours[0].terminated == reference[0].terminated


def test_a_replay_above_the_action_repeat_flies_otherwise(coax_run: Path) -> None:
    """The estimator fed the decision steps only: the same spaces, another flight."""
    recorded = _recorded(coax_run)
    settings = EnvSettings.from_mapping(recorded)
    raw = gymnasium.make(COAX, **settings.env_kwargs)
    right = load_sb3_agent(coax_run / "final_model.zip", raw)
    outer = observation_wrap(tuple(recorded["obs_keys"]), tuple(recorded["delta_keys"]))

    def above(env: gymnasium.Env[Any, Any]) -> gymnasium.Env[Any, Any]:
        return outer(build_observation(env, recorded["observation"]))

    wrong = SB3Agent(right.model, raw, wrap=above, action_repeat=REPEAT, normalizer=right.normalizer)
    same = _fly_both(coax_run, COAX, wrong)
    assert same[0]  # the first decision sees the first sample in both
    assert not all(same)
    raw.close()


def test_a_replay_without_or_with_swapped_wrappers_is_refused(coax_run: Path) -> None:
    recorded = _recorded(coax_run)
    raw = gymnasium.make(COAX, **recorded["env_kwargs"])
    model = coax_run / "final_model.zip"
    for observation, missing in (
        (COAX_OBSERVATION[:1], "'laser_sectors'"),
        (COAX_OBSERVATION[1:], "'estimate'"),
    ):
        with pytest.raises(AgentError, match=rf"obs_keys \[{missing}\] are not in the observation keys"):
            load_sb3_agent(model, raw, run_config={**recorded, "observation": observation})
    with pytest.raises(AgentError, match=r"obs_keys \['estimate', 'laser_sectors'\] are not in"):
        load_sb3_agent(model, raw, run_config={**recorded, "observation": None})
    fewer = [COAX_OBSERVATION[0], {"wrapper": "LaserFeatures", "kwargs": {"n_sectors": 6}}]
    with pytest.raises(AgentError, match="trained on observations"):
        load_sb3_agent(model, raw, run_config={**recorded, "observation": fewer})
    with pytest.raises(AgentError, match="CornerEstimatedState needs Dict observations with"):
        load_sb3_agent(model, raw, run_config={**recorded, "observation": COAX_OBSERVATION[::-1]})
    raw.close()


def test_evaluate_policy_replays_the_run(coax_run: Path) -> None:
    """train.evaluate_policy (the sb3: loop) equals its own loop over the wrapped environment."""
    model = coax_run / "final_model.zip"
    settings = settings_for(COAX, model)
    assert settings.observation == tuple(COAX_OBSERVATION)
    wrapped = settings.make()
    reference = run_episodes(wrapped, load_policy(model, wrapped, algo="ppo"), [4])
    wrapped.close()
    ours = run_model_episodes(settings, model, [4], algo="ppo")
    assert [r.length for r in ours] == [r.length for r in reference]
    assert ours[0].episode_return == pytest.approx(reference[0].episode_return, rel=1e-12, abs=1e-12)
    assert ours[0].terminated == reference[0].terminated


def _run_main(
    tmp: Path, capsys: pytest.CaptureFixture[str], *options: str, env_id: str = QUAD, **hp: Any
) -> str:
    """``main`` with a tiny file; asserts exit status 2, one stderr line and no run folder."""
    argv = ["--env", env_id, "--algo", "ppo", "--out", str(tmp / "r"),
            "--hyperparams", str(_hyperparams(tmp, env_id, **hp)), *options]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("python -m train.train: error: "), err
    assert not (tmp / "r" / "config.yaml").exists()
    return err


def test_bad_observation_inputs_are_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _run_main(tmp_path, capsys, "--observation", "CornerEstimatedState,LaserFeature")
    choices = "CornerEstimatedState, MapEstimatedState, OdometryEstimatedState, LaserFeatures"
    assert "unknown observation wrapper 'LaserFeature'" in err and choices in err
    err = _run_main(tmp_path, capsys, "--observation", "OracleVelocityCommand")
    assert "is a command wrapper" in err and "--command" in err
    err = _run_main(tmp_path, capsys, "--observation", "LaserFeatures,LaserFeatures")
    assert "LaserFeatures is named twice" in err
    err = _run_main(tmp_path, capsys, "--observation-kwargs", '{"LaserFeatures": {}}')
    assert "--observation-kwargs names ['LaserFeatures'], not among the observation wrappers []" in err
    err = _run_main(
        tmp_path, capsys, "--observation", "LaserFeatures", "--observation-kwargs", "{n_sectors: 3}"
    )
    assert "--observation-kwargs: not JSON" in err
    err = _run_main(tmp_path, capsys, "--observation", "LaserFeatures", "--observation-kwargs",
                    '{"LaserFeatures": {"n_sectors": 0}}')  # fmt: skip
    assert "LaserFeatures" in err and "n_sectors must be in [1, n_beams=1081], got 0" in err
    err = _run_main(tmp_path, capsys, "--observation", "LaserFeatures", "--observation-kwargs",
                    '{"LaserFeatures": {"sectors": 8}}')  # fmt: skip
    assert "cannot build LaserFeatures" in err and "sectors" in err
    # A corner estimator outside a corner task, and entries of the file that are not there.
    err = _run_main(
        tmp_path, capsys, "--observation", "CornerEstimatedState", env_id="uav_envs/QuadWaypoints-v0"
    )
    assert "cannot build CornerEstimatedState" in err and "corner task" in err
    err = _run_main(tmp_path, capsys, observation=[{"wrapper": "Bogus"}])
    assert "QuadHover-v0/ppo: observation: unknown observation wrapper 'Bogus'" in err
    err = _run_main(tmp_path, capsys, "--observation", "LaserFeatures")  # obs_keys asks for estimate
    assert "obs_keys ['estimate'] not in the observation keys" in err
    err = _run_main(
        tmp_path, capsys, "--observation", "CornerEstimatedState,LaserFeatures", "--vec", "native"
    )
    assert "--vec native cannot run the observation wrappers ['CornerEstimatedState', 'LaserFeatures']" in err


def test_observation_options_keep_and_replace_the_file(tmp_path: Path) -> None:
    from train.train import apply_observation_options

    hp = load_hyperparams(_hyperparams(tmp_path, QUAD, observation=QUAD_OBSERVATION))
    config = resolve(QUAD, "ppo", hp)
    assert config.observation == QUAD_OBSERVATION
    assert apply_observation_options(config, None, None).observation == QUAD_OBSERVATION
    assert apply_observation_options(config, "none", None).observation is None
    # A wrapper the file names keeps its arguments there; the order is the option's.
    swapped = apply_observation_options(config, "LaserFeatures,CornerEstimatedState", None).observation
    assert swapped == QUAD_OBSERVATION[::-1]
    replaced = apply_observation_options(config, None, '{"LaserFeatures": {"n_sectors": 9}}').observation
    assert replaced == [QUAD_OBSERVATION[0], {"wrapper": "LaserFeatures", "kwargs": {"n_sectors": 9}}]


def test_observation_setting_forms() -> None:
    canonical = [
        {"wrapper": "CornerEstimatedState", "kwargs": {}},
        {"wrapper": "LaserFeatures", "kwargs": {}},
    ]
    assert observation_setting(None) is None and observation_setting([]) is None
    assert observation_setting("CornerEstimatedState, LaserFeatures") == canonical
    assert observation_setting(["CornerEstimatedState", {"wrapper": "LaserFeatures"}]) == canonical
    assert observation_setting({"wrapper": "LaserFeatures", "kwargs": {"k_lines": 2}}) == [
        {"wrapper": "LaserFeatures", "kwargs": {"k_lines": 2}}
    ]
    with pytest.raises(AgentError, match="delta_keys"):
        observation_setting("ObservationDelta")
    with pytest.raises(AgentError, match="kwargs must be a mapping"):
        observation_setting([{"wrapper": "LaserFeatures", "kwargs": [3]}])
    with pytest.raises(AgentError, match="each entry must be"):
        observation_setting([{"wrapper": "LaserFeatures", "kwarg": {}}])
    with pytest.raises(AgentError, match="must be a wrapper name"):
        observation_setting(3)
    # The entries the wrappers add are computed from the sensors: not ground-truth keys.
    env = build_observation(gymnasium.make(QUAD), canonical)
    added = set(env.observation_space.spaces) - set(gymnasium.make(QUAD).observation_space.spaces)  # type: ignore[attr-defined]
    assert added == {"estimate", "laser_sectors"}
    env.close()
