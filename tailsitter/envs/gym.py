"""Gymnasium adapter (the optional extra ``rl``: ``pip install 'tailsitter[rl]'``).

Importing this module registers, with Gymnasium's registry (a process-wide table that is
Gymnasium's, not ours; registering twice is a no-op):

- ``tailsitter/Hover-v0``, ``tailsitter/AttitudeRecovery-v0``, ``tailsitter/Transition-v0``:
  :class:`TailsitterEnv` over :func:`tailsitter.envs.load` of ``hover``,
  ``attitude_recovery`` and ``transition``.

``gymnasium.make("tailsitter/Hover-v0", seed=0, flatten=False, **load_options)``: every
keyword but ``flatten`` and ``render_mode`` goes to :func:`~tailsitter.envs.load` (dotted
scenario keys too). Observations are a ``Dict`` of float64 ``Box``es (the dm_env
observation's keys and order), or with ``flatten=True`` one ``Box`` of them concatenated in
that order. ``reset(seed=s)`` draws the next episodes from ``s``'s stream (as
``load(..., seed=s)`` would); ``reset()`` draws the next one. ``terminated`` is an end with
discount 0 (crash, divergence, out of the arena), ``truncated`` the time limit;
``info["end"]`` says which (``"crashed"``, ``"diverged"``, ``"left the arena"``, ``"time
limit"``), and ``info["time_s"]`` is the simulated time. No rendering.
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
        self.render_mode = None
        self.dm_env = load(task, **options)
        self._flatten = flatten
        spec = self.dm_env.observation_spec()
        self._keys = tuple(spec)
        bounded = self.dm_env.action_spec()
        self.action_space = spaces.Box(
            low=np.broadcast_to(bounded.minimum, bounded.shape).astype(np.float64),
            high=np.broadcast_to(bounded.maximum, bounded.shape).astype(np.float64),
            dtype=np.float64,
        )
        boxes: dict[str, spaces.Space[Any]] = {
            key: spaces.Box(-np.inf, np.inf, shape=s.shape, dtype=np.float64) for key, s in spec.items()
        }
        if flatten:
            size = sum(int(np.prod(s.shape)) for s in spec.values())
            self.observation_space: spaces.Space[Any] = spaces.Box(-np.inf, np.inf, (size,), np.float64)
        else:
            self.observation_space = spaces.Dict(boxes)

    def _observation(self, observation: OrderedDict[str, NDArray[np.float64]]) -> Observation:
        if self._flatten:
            return np.concatenate([observation[k] for k in self._keys])
        return {k: observation[k] for k in self._keys}

    def _info(self) -> dict[str, Any]:
        return {"end": self.dm_env.task.end, "time_s": self.dm_env.physics.time()}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self.dm_env.task.reseed(seed)
        timestep = self.dm_env.reset()
        return self._observation(timestep.observation), self._info()

    def step(
        self, action: NDArray[np.float64]
    ) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        timestep = self.dm_env.step(action)
        if timestep.first():  # stepped past an end without a reset: dm_env has started anew
            return self._observation(timestep.observation), 0.0, False, False, self._info()
        ended = timestep.last()
        terminated = bool(ended and timestep.discount == 0.0)
        truncated = bool(ended and not terminated)
        reward = float(timestep.reward)
        return self._observation(timestep.observation), reward, terminated, truncated, self._info()


def _register() -> None:
    for env_id, task in IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=f"{__name__}:TailsitterEnv", kwargs={"task": task})


_register()
