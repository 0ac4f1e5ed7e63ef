"""The paper's own longitudinal model (Sec. IV, Eqs. 30-39), integrated without MuJoCo.

A point mass in the vertical plane, x forward, z UP (see :mod:`tailsitter.control.trajectory`):

    m (x'', z'') = G + L + D + T                     (30), with Eqs. 32-38
    theta' = a (theta_c - theta)                     (31)

Thrust T and the pitch command theta_c come from the feedback-linearising generator,
Eqs. 43-46, evaluated continuously (at every stage of the integrator, as in the paper's
Simulink model, not at a sampled control rate), with CL and CD at the current (measured)
pitch. The pitch difference in Eq. 31 is wrapped to [-pi, pi] (theta_c is an angle: the
attitude loop turns the short way). The point mass has no ground: z = 0 is just an altitude.
At zero airspeed the aerodynamic force vanishes (see :mod:`tailsitter.control.trajectory`).

Integration: classical RK4 with one fixed step for the whole flight. The step must resolve the
stiff pitch loop: with CL, CD at the measured pitch, ``d theta_c / d theta`` is about
``-CL_alpha q S / T``, ~ -800 in cruise on the NACA 0012 where the thrust only balances the
drag, so Eq. 31 has an eigenvalue near ``-800 a``. RK4 is stable for ``|lambda| dt < 2.785``;
:func:`stable_step_s` picks the step from ``a``.

:class:`TransitionSeries` is the data behind every panel of the paper's Figs. 7 and 8; the
6-DOF MuJoCo reproduction produces the same dataclass (north and up positions, pitch from the
horizontal), so one plotting function serves both.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailsitter.control.trajectory import (
    PointMass,
    TrajectoryGains,
    ab_terms,
    aero_acceleration,
    thrust_and_pitch,
    wrap_angle,
)
from tailsitter.paths import LongitudinalPath, PathSample, ReferencePath


def _column(values: ArrayLike, name: str, n: int | None = None) -> NDArray[np.float64]:
    a = np.array(values, dtype=float)
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        raise ValueError(f"{name} must be a 1-D array of {n} samples, got shape {a.shape}")
    a.setflags(write=False)
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class TransitionSeries:
    """The time series of Figs. 7 and 8: longitudinal plane, x forward, z up; s, rad, N, m.

    (a) ``pitch_rad`` (from the horizontal, pi/2 = hover), (b) ``thrust_n``, (c) ``x_m`` with
    ``x_desired_m``, (d) x error, (e) ``z_m`` with ``z_desired_m``, (f) z error. Errors are
    actual - desired. Arrays are read-only copies of equal length.
    """

    time_s: NDArray[np.float64]
    pitch_rad: NDArray[np.float64]
    thrust_n: NDArray[np.float64]
    x_m: NDArray[np.float64]
    x_desired_m: NDArray[np.float64]
    z_m: NDArray[np.float64]
    z_desired_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        n = None
        for field in dataclasses.fields(self):
            column = _column(getattr(self, field.name), field.name, n)
            n = column.shape[0]
            object.__setattr__(self, field.name, column)

    @property
    def x_error_m(self) -> NDArray[np.float64]:
        out: NDArray[np.float64] = self.x_m - self.x_desired_m
        return out

    @property
    def z_error_m(self) -> NDArray[np.float64]:
        out: NDArray[np.float64] = self.z_m - self.z_desired_m
        return out

    def columns(self) -> dict[str, NDArray[np.float64]]:
        """Every panel's data by name, units in the names (for a CSV): the fields and errors."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {**out, "x_error_m": self.x_error_m, "z_error_m": self.z_error_m}


@dataclasses.dataclass(frozen=True)
class PlaneState:
    """Position (m), velocity (m/s), x forward, z up, and pitch from the horizontal (rad)."""

    x_m: float
    z_m: float
    x_dot_m_s: float
    z_dot_m_s: float
    pitch_rad: float


@dataclasses.dataclass(frozen=True, eq=False)
class LongitudinalRun:
    """A run of :func:`simulate_longitudinal`: the figure data plus what explains it.

    At each recorded time: ``pitch_command_rad`` (Eq. 46), ``alpha_rad``, ``cl``, ``cd`` at
    the measured pitch, ``airspeed_m_s``, the velocity components and the flight-path angle;
    ``dt_s`` is the integration step used.
    """

    series: TransitionSeries
    pitch_command_rad: NDArray[np.float64]
    alpha_rad: NDArray[np.float64]
    cl: NDArray[np.float64]
    cd: NDArray[np.float64]
    airspeed_m_s: NDArray[np.float64]
    x_dot_m_s: NDArray[np.float64]
    z_dot_m_s: NDArray[np.float64]
    flight_path_angle_rad: NDArray[np.float64]
    dt_s: float
    interrupted: bool = False  # a KeyboardInterrupt ended the run before its duration


def derivatives(
    model: PointMass,
    gains: TrajectoryGains,
    pitch_gain_per_s: float,
    state: tuple[float, float, float, float, float],
    reference: PathSample,
) -> tuple[tuple[float, float, float, float, float], tuple[float, float, float, float, float]]:
    """Eqs. 30-39 and 31 with the generator's T and theta_c (Eqs. 43-46) at this state.

    ``state = (x, z, x', z', theta)``. Returns its time derivative and
    ``(T, theta_c, alpha, CL, CD)``. (The integrator runs a float-only copy of this.)
    """
    x, z, x_dot, z_dot, theta = state
    ax, az, alpha, cl, cd = aero_acceleration(model, theta, x_dot, z_dot)
    g = model.gravity_m_s2
    # Eqs. 43-44 with the plant's own (L + D)/m: the generator inverts the exact model.
    a_term, b_term = ab_terms(g, ax, az, gains, (x, z), (x_dot, z_dot), reference)
    thrust, theta_c = thrust_and_pitch(model.mass_kg, a_term, b_term)
    t_over_m = thrust / model.mass_kg
    rate = (
        x_dot,
        z_dot,
        ax + t_over_m * math.cos(theta),  # Eq. 39
        az - g + t_over_m * math.sin(theta),
        pitch_gain_per_s * wrap_angle(theta_c - theta),  # Eq. 31
    )
    return rate, (thrust, theta_c, alpha, cl, cd)


def stable_step_s(pitch_gain_per_s: float, stiffness: float = 800.0) -> float:
    """An RK4 step that resolves the pitch loop: ``2 / (a * stiffness)``, at most 10 ms.

    ``stiffness`` bounds ``1 + |d theta_c / d theta|`` (~ 1 + CL_alpha / CD in cruise: 750-800
    on the NACA 0012 at 2 deg). On the Fig. 7 flight at a = 10/s RK4 diverges between 0.3
    and 0.4 ms, i.e. ``|lambda|`` is 7,000-9,300 /s; 2 / (10 * 800) = 0.25 ms keeps
    ``|lambda| dt`` <= 2.3 under RK4's limit 2.785.
    """
    return min(0.01, 2.0 / (pitch_gain_per_s * stiffness))


def simulate_longitudinal(
    model: PointMass,
    path: ReferencePath,
    gains: TrajectoryGains,
    pitch_gain_per_s: float,
    *,
    duration_s: float | None = None,
    dt_s: float | None = None,
    record_dt_s: float = 0.05,
    initial: PlaneState | None = None,
    progress: Callable[[float], None] | None = None,
    plant_mass_kg: float | None = None,
) -> LongitudinalRun:
    """Fly ``path`` with the paper's point mass and generator; record every ``record_dt_s``.

    ``pitch_gain_per_s`` is Eq. 31's ``a`` (1/s). ``duration_s`` defaults to the path's (the
    run takes whole steps and ends at the first step at or after it, which is recorded too);
    ``dt_s`` defaults to :func:`stable_step_s`; ``record_dt_s`` is rounded to whole steps.
    ``initial`` defaults to the path's start, at its velocity, with the pitch that the
    generator commands there at pitch pi/2 (exact when the path starts at rest, where
    theta_c does not depend on the pitch). ``progress`` is called with the simulated time
    after each block of steps; a ``KeyboardInterrupt`` (raised by it or by Ctrl-C) ends the
    run early, and what was flown up to then is returned with ``interrupted`` set.
    ``plant_mass_kg`` (default: the model's) is model error: the generator designs on
    ``model``, the point mass it flies has this mass (its forces divided by it).
    """
    if not pitch_gain_per_s > 0.0:
        raise ValueError(f"the pitch gain a must be positive, got {pitch_gain_per_s}")
    end = path.duration_s if duration_s is None else duration_s
    h = stable_step_s(pitch_gain_per_s) if dt_s is None else dt_s
    if not (h > 0.0 and end > 0.0):
        raise ValueError(f"need a positive step and duration, got {h} and {end}")
    every = max(1, round(record_dt_s / h))
    n_steps = math.ceil(end / h - 1e-9)
    if initial is None:
        start = path.sample(0.0)
        x0 = (*start.position_m, *start.velocity_m_s, 0.5 * math.pi)
        _, (_, theta0, *_) = derivatives(model, gains, pitch_gain_per_s, x0, start)
        initial = PlaneState(*start.position_m, *start.velocity_m_s, theta0)

    rec = np.empty((n_steps // every + 1, 13))
    ratio = 1.0 if plant_mass_kg is None else model.mass_kg / plant_mass_kg
    rhs = _fast_rhs(model, gains, pitch_gain_per_s, ratio)
    outputs = _outputs(model, gains)
    x, z, u, w, th = (
        initial.x_m,
        initial.z_m,
        initial.x_dot_m_s,
        initial.z_dot_m_s,
        initial.pitch_rad,
    )
    half, sixth = 0.5 * h, h / 6.0
    ref_now = _references(path, [0.0])[0]
    rows = 0  # rows of rec filled
    steps = 0  # steps taken
    interrupted = False
    try:
        for first in range(0, n_steps, _BLOCK_STEPS):
            # The path does not depend on the state: sample it ahead, a block of steps at a
            # time, at every step's midpoint (RK4 stages 2 and 3) and end (stage 4).
            block = range(first, min(first + _BLOCK_STEPS, n_steps))
            mids = _references(path, [(j + 0.5) * h for j in block])
            ends = _references(path, [(j + 1) * h for j in block])
            for j, ref_mid, ref_end in zip(block, mids, ends, strict=True):
                if j % every == 0:
                    rec[j // every] = (j * h, th, x, z, u, w, *outputs(x, z, u, w, th, ref_now))
                    rows = j // every + 1
                a1, b1, c1, d1, e1 = rhs(x, z, u, w, th, ref_now)
                a2, b2, c2, d2, e2 = rhs(
                    x + half * a1, z + half * b1, u + half * c1, w + half * d1, th + half * e1, ref_mid
                )
                a3, b3, c3, d3, e3 = rhs(
                    x + half * a2, z + half * b2, u + half * c2, w + half * d2, th + half * e2, ref_mid
                )
                a4, b4, c4, d4, e4 = rhs(x + h * a3, z + h * b3, u + h * c3, w + h * d3, th + h * e3, ref_end)
                x += sixth * (a1 + 2.0 * (a2 + a3) + a4)
                z += sixth * (b1 + 2.0 * (b2 + b3) + b4)
                u += sixth * (c1 + 2.0 * (c2 + c3) + c4)
                w += sixth * (d1 + 2.0 * (d2 + d3) + d4)
                th += sixth * (e1 + 2.0 * (e2 + e3) + e4)
                ref_now = ref_end
                steps = j + 1
            if progress is not None:
                progress(steps * h)
    except KeyboardInterrupt:
        interrupted = True
        ref_now = _references(path, [steps * h])[0]
    # The final state is always recorded, on the record grid or not.
    last = (steps * h, th, x, z, u, w, *outputs(x, z, u, w, th, ref_now))
    if steps % every == 0 and steps // every < len(rec):
        rec[steps // every] = last
        rec = rec[: steps // every + 1]
    else:
        rec = np.vstack([rec[:rows], last])

    time_s, pitch, x_m, z_m, x_dot, z_dot, xd, zd, thrust, theta_c, alpha, cl, cd = rec.T
    return LongitudinalRun(
        series=TransitionSeries(time_s, pitch, thrust, x_m, xd, z_m, zd),
        pitch_command_rad=_column(theta_c, "pitch_command_rad"),
        alpha_rad=_column(alpha, "alpha_rad"),
        cl=_column(cl, "cl"),
        cd=_column(cd, "cd"),
        airspeed_m_s=_column(np.hypot(x_dot, z_dot), "airspeed_m_s"),
        x_dot_m_s=_column(x_dot, "x_dot_m_s"),
        z_dot_m_s=_column(z_dot, "z_dot_m_s"),
        flight_path_angle_rad=_column(np.arctan2(z_dot, x_dot), "flight_path_angle_rad"),
        dt_s=h,
        interrupted=interrupted,
    )


_BLOCK_STEPS = 4096  # path samples computed ahead per block of steps (~0.4 MB of floats)

_Reference = tuple[float, float, float, float, float, float]
_Rates = tuple[float, float, float, float, float]


def _references(path: ReferencePath, times_s: list[float]) -> list[_Reference]:
    """(xd, zd, xd', zd', xd'', zd'') at each time; vectorised for a LongitudinalPath."""
    if isinstance(path, LongitudinalPath):
        a = path.sample_arrays(times_s)
        columns = ("x_m", "z_m", "x_dot_m_s", "z_dot_m_s", "x_ddot_m_s2", "z_ddot_m_s2")
        return list(zip(*(a[c].tolist() for c in columns), strict=True))
    out = []
    for t in times_s:
        s = path.sample(t)
        out.append((*s.position_m, *s.velocity_m_s, *s.acceleration_m_s2))
    return out


def _fast_rhs(
    model: PointMass, gains: TrajectoryGains, pitch_gain_per_s: float, mass_ratio: float = 1.0
) -> Callable[[float, float, float, float, float, _Reference], _Rates]:
    """The state derivative of :func:`derivatives` in local floats, for the inner loop (the
    same equations; ``tests/test_longitudinal.py`` checks that the two agree). ``mass_ratio``
    is the model's mass over the plant's: the forces the generator asks for, on the plant."""
    r = mass_ratio
    lift_drag = model.section.lift_drag
    k_aero = model.aero_factor_per_m
    g = model.gravity_m_s2
    kp, kd, a = gains.kp_per_s2, gains.kd_per_s, pitch_gain_per_s
    if gains.feedback_limit_m_s2 != math.inf:
        raise ValueError("the point-mass model flies the paper's unclipped Eqs. 43-44")
    pi, tau = math.pi, 2.0 * math.pi
    atan2, hypot, cos, sin, remainder = math.atan2, math.hypot, math.cos, math.sin, math.remainder

    def rhs(x: float, z: float, u: float, w: float, th: float, ref: _Reference) -> _Rates:
        alpha = th - atan2(w, u)
        if alpha > pi or alpha < -pi:
            alpha = remainder(alpha, tau)
        cl, cd = lift_drag(alpha)
        kv = k_aero * hypot(u, w)
        ax = kv * (-u * cd - w * cl)  # Eq. 38
        az = kv * (-w * cd + u * cl)
        xd, zd, xd_dot, zd_dot, xd_ddot, zd_ddot = ref
        a_term = ax - xd_ddot + kd * (u - xd_dot) + kp * (x - xd)  # Eq. 43
        b_term = -g + az - zd_ddot + kd * (w - zd_dot) + kp * (z - zd)  # Eq. 44
        t_over_m = hypot(a_term, b_term)  # Eq. 45
        error = atan2(-b_term, -a_term) - th  # Eq. 46
        if error > pi or error < -pi:
            error = remainder(error, tau)
        return (
            u,
            w,
            r * ax + r * t_over_m * cos(th),  # Eq. 39 (r = 1 without model error: exact)
            r * az - g + r * t_over_m * sin(th),
            a * error,  # Eq. 31
        )

    return rhs


def _outputs(
    model: PointMass, gains: TrajectoryGains
) -> Callable[[float, float, float, float, float, _Reference], tuple[float, ...]]:
    """What is recorded besides the state: xd, zd, T, theta_c, alpha, CL, CD."""

    def outputs(x: float, z: float, u: float, w: float, th: float, ref: _Reference) -> tuple[float, ...]:
        ax, az, alpha, cl, cd = aero_acceleration(model, th, u, w)
        sample = PathSample(0.0, (ref[0], ref[1]), (ref[2], ref[3]), (ref[4], ref[5]), (0.0, 0.0))
        a_term, b_term = ab_terms(model.gravity_m_s2, ax, az, gains, (x, z), (u, w), sample)
        thrust, theta_c = thrust_and_pitch(model.mass_kg, a_term, b_term)
        return (ref[0], ref[1], thrust, theta_c, alpha, cl, cd)

    return outputs
