"""The one place that touches MuJoCo's process-global control callback, ``mjcb_control``.

MuJoCo callbacks are global to the process, not per model. :func:`installed` sets one for
the duration of a ``with`` block and :func:`suspended` clears it (compiling a model while a
Python callback is installed fails in MuJoCo); both always put the previous callback back,
also on error. Nothing else in the package calls ``mujoco.set_mjcb_control``.

Both hold :data:`_GLOBAL_CALLBACK`, one re-entrant lock for the process, for their block:
``mj_step`` releases the GIL, so two simulators stepping in two threads would otherwise
install and restore out of order, and one thread's steps would run with the other's
callback, or none. Stepping from several threads is therefore serialised here (the lock is
the one piece of module state: it guards the one piece of process state, the callback).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from typing import Protocol

import mujoco

ControlCallback = Callable[[mujoco.MjModel, mujoco.MjData], None]
_GLOBAL_CALLBACK = threading.RLock()


class ChainedCallback(Protocol):
    """A control callback that hands foreign models to the callback it replaced."""

    previous: ControlCallback | None

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None: ...


class NativeCallback:
    """A compiled callback (a ctypes function pointer, e.g. a numba ``@cfunc``'s ``.ctypes``).

    It decides for itself which models are its own (tailsitter.plant.native reads a marker
    in the model) and cannot hand the others to a Python callback it replaced: ``previous``
    is kept for :func:`installed`'s bookkeeping only.
    """

    def __init__(self, function: object):
        self.function = function
        self.previous: ControlCallback | None = None


@contextlib.contextmanager
def installed(callback: ChainedCallback | NativeCallback) -> Iterator[None]:
    """Install ``callback`` as ``mjcb_control`` for the block; restore the previous one after."""
    with _GLOBAL_CALLBACK:
        previous = mujoco.get_mjcb_control()
        callback.previous = previous
        mujoco.set_mjcb_control(callback.function if isinstance(callback, NativeCallback) else callback)
        try:
            yield
        finally:
            mujoco.set_mjcb_control(previous)
            callback.previous = None


@contextlib.contextmanager
def suspended() -> Iterator[None]:
    """No control callback for the block (e.g. while compiling); restore the previous one after."""
    with _GLOBAL_CALLBACK:
        previous = mujoco.get_mjcb_control()
        if previous is None:
            yield
            return
        mujoco.set_mjcb_control(None)
        try:
            yield
        finally:
            mujoco.set_mjcb_control(previous)
