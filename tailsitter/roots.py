"""The Illinois variant of regula falsi, shared by the steady-flight trim and the trajectory
generator's pitch root (Dowell & Jarratt, "A modified regula falsi method for computing the
root of an equation", BIT 11, 1971): after two updates on the same side, the other end's
residual is halved, so that the bracket shrinks from both ends (superlinear, never slower
than bisection by much)."""

from __future__ import annotations


def illinois_step(
    a: float, fa: float, b: float, fb: float, side: int, c: float, fc: float
) -> tuple[float, float, float, float, int]:
    """The bracket [a, b] (residuals fa, fb of opposite signs) after the secant point ``c``
    with residual ``fc`` replaces the end of its sign; ``side`` is the end replaced last
    (-1: b, +1: a, 0: none yet), returned updated."""
    if (fc > 0.0) == (fb > 0.0):
        if side == -1:
            fa *= 0.5
        return a, fa, c, fc, -1
    if side == 1:
        fb *= 0.5
    return c, fc, b, fb, 1
