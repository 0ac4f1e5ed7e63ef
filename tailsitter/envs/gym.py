"""Gymnasium adapter (the optional extra ``rl``: ``pip install 'tailsitter[rl]'``).

Importing this module registers, with Gymnasium's registry (a process-wide table that is
Gymnasium's, not ours; registering twice is a no-op):

- ``tailsitter/Hover-v0``, ``tailsitter/AttitudeRecovery-v0``, ``tailsitter/Transition-v0``:
  :class:`TailsitterEnv` over :func:`tailsitter.envs.load` of ``hover``,
  ``attitude_recovery`` and ``transition``.

``gymnasium.make("tailsitter/Hover-v0", seed=0, flatten=False, **load_options)``: every
keyword but ``flatten`` and ``render_mode`` goes to :func:`~tailsitter.envs.load` (dotted
scenario keys too; ``flat_observation`` is ``flatten``'s). Observations are a ``Dict`` of
float64 ``Box``es in the dm_env observation's order (not sorted, so Gymnasium's
``FlattenObservation`` gives the ``flatten=True`` vector), or with ``flatten=True`` one
``Box``, the environment's own flat observation (:func:`~tailsitter.envs.load`'s
``flat_observation``: the same arrays concatenated in that order). ``reset(seed=s)`` draws
the next episodes from ``s``'s stream (as ``load(..., seed=s)`` would); ``reset()`` draws the
next one. ``terminated`` is an end with discount 0 (crash, divergence, out of the arena),
``truncated`` the time limit; ``info["end"]`` says which (``"crashed"``, ``"diverged"``,
``"left the arena"``, ``"time limit"``), and ``info["time_s"]`` is the simulated time.
``step()`` after an end, or before the first ``reset()``, is a ``RuntimeError`` (dm_env
would start a new episode unasked). No rendering.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, SupportsFloat

import numpy as np
from numpy.typing import NDArray

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as error:  # the optional extra
    raise ImportError(
        "tailsitter.envs.gym needs Gymnasium: pip install 'tailsitter[rl]' (or gymnasium)"
    ) from error

from tailsitter.envs.suite import load

IDS: Mapping[str, str] = MappingProxyType(
    {
        "tailsitter/Hover-v0": "hover",
        "tailsitter/AttitudeRecovery-v0": "attitude_recovery",
        "tailsitter/Transition-v0": "transition",
    }
)

Observation = dict[str, NDArray[np.float64]] | NDArray[np.float64]


class TailsitterEnv(gymnasium.Env[Observation, NDArray[np.float64]]):
    """A :func:`tailsitter.envs.load` environment behind Gymnasium's API (module docstring)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012  # Gymnasium's class attribute

    def __init__(
        self, task: str = "hover", *, flatten: bool = False, render_mode: str | None = None, **options: Any
    ):
        if render_mode is not None:
            raise ValueError(f"no render modes, got {render_mode!r}")
        if "flat_observation" in options:
            raise TypeError("pass flatten=, not flat_observation= (the Gym observation is flatten's)")
        self.render_mode = None
        self.dm_env = load(task, flat_observation=flatten, **options)
        self._flatten = flatten
        self._stepping: str | None = "no episode: call reset() before step()"  # why not, or None
        spec = self.dm_env.observation_spec()
        bounded = self.dm_env.action_spec()
        self.action_space = spaces.Box(
            low=np.broadcast_to(bounded.minimum, bounded.shape).astype(np.float64),
            high=np.broadcast_to(bounded.maximum, bounded.shape).astype(np.float64),
            dtype=np.float64,
        )
        # An OrderedDict: given a plain dict, spaces.Dict sorts the keys.
        boxes: OrderedDict[str, spaces.Space[Any]] = OrderedDict(
            (key, spaces.Box(-np.inf, np.inf, shape=s.shape, dtype=np.float64)) for key, s in spec.items()
        )
        if flatten:  # the one array of the environment's flat observation
            (flat,) = boxes.values()
            self.observation_space: spaces.Space[Any] = flat
        else:
            self.observation_space = spaces.Dict(boxes)

    def _observation(self, observation: OrderedDict[str, NDArray[np.float64]]) -> Observation:
        if self._flatten:
            (flat,) = observation.values()
            return flat
        return dict(observation)

    def _info(self) -> dict[str, Any]:
        return {"end": self.dm_env.task.end, "time_s": self.dm_env.physics.time()}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self.dm_env.task.reseed(seed)
        timestep = self.dm_env.reset()
        self._stepping = None
        return self._observation(timestep.observation), self._info()

    def step(
        self, action: NDArray[np.float64]
    ) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._stepping is not None:
            raise RuntimeError(self._stepping)
        timestep = self.dm_env.step(action)
        ended = timestep.last()
        if ended:
            self._stepping = "episode ended: call reset() before step()"
        terminated = bool(ended and timestep.discount == 0.0)
        truncated = bool(ended and not terminated)
        reward = float(timestep.reward)
        return self._observation(timestep.observation), reward, terminated, truncated, self._info()


def _register() -> None:
    for env_id, task in IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=f"{__name__}:TailsitterEnv", kwargs={"task": task})


_register()
