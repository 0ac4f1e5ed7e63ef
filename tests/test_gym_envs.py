"""The Gymnasium adapter: registration, Gymnasium's own checker, and what its flags mean."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402  # after the importorskip

from tailsitter.envs import gym as tailsitter_gym  # noqa: E402  # registers the ids

IDS = tuple(tailsitter_gym.IDS)


def test_importing_the_adapter_registers_every_task() -> None:
    assert set(IDS) == {"tailsitter/Hover-v0", "tailsitter/AttitudeRecovery-v0", "tailsitter/Transition-v0"}
    for env_id in IDS:
        assert env_id in gymnasium.registry
    assert set(tailsitter_gym.IDS.values()) == {"hover", "attitude_recovery", "transition"}


# The observations are physical quantities with no bound (speeds, rates, errors): the
# checker's warning that an infinite Box bound is "probably too high" is expected.
@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")
@pytest.mark.parametrize("flatten", [False, True])
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasiums_checker_passes(env_id: str, flatten: bool) -> None:
    env = gymnasium.make(env_id, flatten=flatten, time_limit_s=0.5)
    check_env(env.unwrapped)
    env.close()


def test_flattened_observations_are_the_dict_in_its_order() -> None:
    as_dict = tailsitter_gym.TailsitterEnv("hover", seed=3)
    flat = tailsitter_gym.TailsitterEnv("hover", seed=3, flatten=True)
    obs, _ = as_dict.reset()
    vector, _ = flat.reset()
    assert isinstance(obs, dict)
    assert list(obs) == list(as_dict.dm_env.observation_spec())
    np.testing.assert_array_equal(vector, np.concatenate(list(obs.values())))
    assert flat.observation_space.shape == (sum(v.size for v in obs.values()),)


def test_a_crash_terminates_and_the_time_limit_truncates() -> None:
    env = gymnasium.make("tailsitter/Hover-v0", seed=0)
    env.reset()
    steps, terminated, truncated, info = 0, False, False, {}
    while not (terminated or truncated):  # half throttle: it sinks and crashes (test_envs.py)
        _, _, terminated, truncated, info = env.step(np.zeros(4))
        steps += 1
    assert (terminated, truncated, info["end"]) == (True, False, "crashed")
    env = gymnasium.make("tailsitter/AttitudeRecovery-v0", time_limit_s=0.3)
    env.reset(seed=1)
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, tailsitter_gym.TailsitterEnv)
    plant = unwrapped.dm_env.task.plant
    hover = 2.0 * math.sqrt(plant.weight_n / plant.max_thrust_n) - 1.0  # the hover throttle
    for _ in range(30):
        _, reward, terminated, truncated, info = env.step(np.array([hover, 0.0, 0.0, 0.0]))
    assert (terminated, truncated, info["end"]) == (False, True, "time limit")
    assert info["time_s"] == pytest.approx(0.3)
    assert 0.0 <= float(reward) <= 1.0


def test_reset_with_a_seed_replays_the_starts_of_that_seed() -> None:
    options: dict[str, Any] = {"time_limit_s": 1.0}
    env = gymnasium.make("tailsitter/Transition-v0", **options)
    first, _ = env.reset(seed=5)
    second, _ = env.reset()
    fresh = tailsitter_gym.TailsitterEnv("transition", seed=5, **options)
    for expected in (first, second):
        obs, _ = fresh.reset()
        assert isinstance(obs, dict)
        assert isinstance(expected, dict)
        for key in obs:
            np.testing.assert_array_equal(obs[key], expected[key])
