"""One independent random stream per random part of a run, all from the scenario's seed.

``stream(seed, "wind.dryden")`` is a generator that depends only on the seed and the part's
name, so adding a sensor never changes the turbulence, and the same seed gives the same
numbers bit for bit. (The initial-state draws keep ``default_rng(seed)``, which predates this:
changing them would change every seeded run on record.)
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, name: str) -> np.random.Generator:
    """The generator of the random part ``name`` (e.g. ``"sensors.imu"``) in a run of ``seed``."""
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    key = zlib.crc32(name.encode("utf-8"))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key,)))
