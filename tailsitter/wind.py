"""Wind near the ground: shear profiles, the discrete 1-cosine gust and Dryden turbulence
(MIL-F-8785C, Sec. 3.7; MIL-HDBK-1797, App. A), pure functions and seeded generators.

Units SI; the standard's feet appear only where its formulas are written in them. Dryden
components are along the mean wind (u), across it (v) and vertical (w), as the standard
defines them, not in any body or NED axes: turning them into the world is the caller's
choice (the mean wind's heading).

Dryden, as simulated here (each check in ``tests/test_wind.py``):

- longitudinal, ``H_u(s) = sigma_u sqrt(2 T_u) / (1 + T_u s)``;
- lateral and vertical, ``H(s) = sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2``;

with ``T = L / V`` (scale length over airspeed, the frozen-turbulence hypothesis) and unit
two-sided white noise: the variance of each is sigma^2, its two-sided spectrum
``|H(i omega)|^2`` per rad/s, its autocorrelation ``sigma^2 exp(-xi / L)`` (u) and
``sigma^2 (1 - xi / 2L) exp(-xi / L)`` (v, w) at separation ``xi = V tau`` (MIL-F-8785C
Table 3.7.2). Sampled exactly: the filters' state advances by its own transition matrix and
a Gaussian of the covariance the noise adds over one step (no Euler error, any step).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tailsitter import schema
from tailsitter.seeding import stream
from tailsitter.vectors import mat_vec

FT = 0.3048  # m per ft
W20_HEIGHT_M = 6.096  # 20 ft: where MIL-F-8785C gives the mean wind (W20), m
LOW_ALTITUDE_RANGE_FT = (10.0, 1000.0)  # MIL-F-8785C's low-altitude model, clamped to it


@dataclasses.dataclass(frozen=True)
class DrydenParameters:
    """Intensities (m/s) and scale lengths (m) of the three linear components."""

    sigma_u: float
    sigma_v: float
    sigma_w: float
    length_u: float
    length_v: float
    length_w: float

    @classmethod
    def low_altitude(cls, altitude_m: float, wind_6m_m_s: float) -> DrydenParameters:
        """MIL-F-8785C Sec. 3.7.2.3 (low altitude, below 1000 ft), with ``h`` in ft:
        ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``, ``sigma_w = 0.1 W20``,
        ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``; ``W20`` the wind at 20 ft
        (6 m). The altitude is clamped to 10-1000 ft, the model's range (below 10 ft the
        scale lengths would vanish)."""
        if wind_6m_m_s < 0.0:
            raise ValueError(f"the wind at 6 m must be >= 0, got {wind_6m_m_s}")
        low, high = LOW_ALTITUDE_RANGE_FT
        h = min(max(altitude_m / FT, low), high)
        k = 0.177 + 0.000823 * h
        sigma_w = 0.1 * wind_6m_m_s
        sigma_uv = sigma_w / k**0.4
        length_uv = h / k**1.2 * FT
        return cls(sigma_uv, sigma_uv, sigma_w, length_uv, length_uv, h * FT)


class DrydenTurbulence:
    """A seeded Dryden generator, stepped at a fixed ``dt_s`` (exact discretisation, see the
    module docstring); starts in its stationary distribution."""

    def __init__(
        self,
        parameters: DrydenParameters,
        airspeed_m_s: float,
        dt_s: float,
        seed: int | np.random.Generator,
    ):
        if airspeed_m_s <= 0.0:
            raise ValueError(f"the airspeed must be > 0 (frozen turbulence), got {airspeed_m_s}")
        if dt_s <= 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        self.parameters = parameters
        self._rng = np.random.default_rng(seed)
        p = parameters
        t_u = p.length_u / airspeed_m_s
        self._a_u = math.exp(-dt_s / t_u)
        self._q_u = p.sigma_u * math.sqrt(-math.expm1(-2.0 * dt_s / t_u))
        self._u = p.sigma_u * float(self._rng.standard_normal())
        self._lateral = [
            _SecondOrder(sigma, length / airspeed_m_s, dt_s, self._rng)
            for sigma, length in ((p.sigma_v, p.length_v), (p.sigma_w, p.length_w))
        ]

    def step(self) -> tuple[float, float, float]:
        """The next sample (u, v, w), m/s."""
        self._u = self._a_u * self._u + self._q_u * float(self._rng.standard_normal())
        v, w = (f.step() for f in self._lateral)
        return self._u, v, w

    def current(self) -> tuple[float, float, float]:
        return self._u, self._lateral[0].output(), self._lateral[1].output()


class _SecondOrder:
    """``sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2`` as ``sqrt(3) z1 + (1 - sqrt(3)) z2``
    with ``z1 = xi / (1 + T s)`` and ``z2 = z1 / (1 + T s)``: state (z1, z2), transition
    ``exp(-h/T) [[1, 0], [h/T, 1]]``, step covariance from the integrals of
    ``exp(-2 tau / T) (1, tau/T, tau^2/T^2) / T^2`` over one step (closed form)."""

    def __init__(self, sigma: float, t: float, h: float, rng: np.random.Generator):
        self._rng = rng
        self._gain = sigma * math.sqrt(t)
        e = math.exp(-h / t)
        self._phi = np.array([[e, 0.0], [e * h / t, e]])
        a = 2.0 / t
        x = a * h
        i0 = -math.expm1(-x) / a
        i1 = _tail_integral(x, 1) / a**2
        i2 = _tail_integral(x, 2) / a**3
        q = np.array([[i0, i1 / t], [i1 / t, i2 / t**2]]) / t**2
        self._chol = _cholesky2(q)
        stationary = np.array([[0.5, 0.25], [0.25, 0.25]]) / t  # the step's integrals to infinity
        self._x = mat_vec(_cholesky2(stationary), rng.standard_normal(2))

    def output(self) -> float:
        z1, z2 = self._x
        return self._gain * (math.sqrt(3.0) * float(z1) + (1.0 - math.sqrt(3.0)) * float(z2))

    def step(self) -> float:
        self._x = mat_vec(self._phi, self._x) + mat_vec(self._chol, self._rng.standard_normal(2))
        return self.output()


def _cholesky2(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """The lower Cholesky factor of a 2x2 positive definite matrix, written out (LAPACK's
    rounding depends on the BLAS under it)."""
    l00 = math.sqrt(float(m[0, 0]))
    l10 = float(m[1, 0]) / l00
    return np.array([[l00, 0.0], [l10, math.sqrt(float(m[1, 1]) - l10 * l10)]])


def _tail_integral(x: float, n: int) -> float:
    """``int_0^x t^n e^-t dt`` for n = 1, 2: the closed forms ``1 - e^-x (1 + x)`` and
    ``2 - e^-x (x^2 + 2x + 2)`` lose every digit to cancellation for a step short against
    the scale time (x -> 0, near hover), so below x = 1 the series
    ``sum_k (-1)^k x^(k+n+1) / (k! (k+n+1))`` (30 terms: below 1e-30 of the sum)."""
    if x >= 1.0:
        e = math.exp(-x)
        return 1.0 - e * (1.0 + x) if n == 1 else 2.0 - e * (x * x + 2.0 * x + 2.0)
    total, term = 0.0, x ** (n + 1)  # term = (-1)^k x^(k+n+1) / k!
    for k in range(30):
        total += term / (k + n + 1)
        term *= -x / (k + 1)
    return total


def dryden(
    duration_s: float,
    dt_s: float,
    *,
    airspeed_m_s: float,
    altitude_m: float,
    wind_6m_m_s: float,
    seed: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Dryden turbulence at low altitude (MIL-F-8785C): ``(times (n,), components (n, 3))``,
    s and m/s, the components along the mean wind, across it and vertical (up), from t = 0
    every ``dt_s`` to ``duration_s``. Same seed, same series bit for bit."""
    gen = DrydenTurbulence(DrydenParameters.low_altitude(altitude_m, wind_6m_m_s), airspeed_m_s, dt_s, seed)
    n = math.floor(duration_s / dt_s + 1e-9) + 1
    out = np.empty((n, 3))
    out[0] = gen.current()
    for i in range(1, n):
        out[i] = gen.step()
    times: NDArray[np.float64] = np.arange(n, dtype=np.float64) * dt_s
    return times, out


def one_cosine_gust(distance_m: float, amplitude_m_s: float, length_m: float) -> float:
    """MIL-F-8785C Sec. 3.7.4 discrete gust: 0 before it, ``(v_m / 2)(1 - cos(pi x / d_m))``
    over its length ``d_m`` (``x`` the distance flown into it), then ``v_m``: as the standard
    defines it, a gust that rises and stays (a gust that falls again is the sum of two, the
    second of opposite sign starting where the first ends its rise)."""
    if length_m <= 0.0:
        raise ValueError(f"the gust length must be > 0, got {length_m}")
    if distance_m <= 0.0:
        return 0.0
    if distance_m >= length_m:
        return amplitude_m_s
    return 0.5 * amplitude_m_s * (1.0 - math.cos(math.pi * distance_m / length_m))


def log_profile(
    height_m: float, wind_ref_m_s: float, *, ref_height_m: float = W20_HEIGHT_M, roughness_m: float
) -> float:
    """The logarithmic wind profile, ``W(h) = W_ref ln(h / z0) / ln(h_ref / z0)`` (MIL-F-8785C
    Sec. 3.7.3.1 with ``h_ref`` = 20 ft and ``z0`` = 0.15 ft for the terminal flight phases, 2 ft
    otherwise); 0 at and below the roughness height."""
    if roughness_m <= 0.0 or ref_height_m <= roughness_m:
        raise ValueError("expected 0 < roughness_m < ref_height_m")
    if height_m <= roughness_m:
        return 0.0
    return wind_ref_m_s * math.log(height_m / roughness_m) / math.log(ref_height_m / roughness_m)


def power_profile(
    height_m: float, wind_ref_m_s: float, *, ref_height_m: float = 10.0, exponent: float = 1.0 / 7.0
) -> float:
    """The power-law wind profile, ``W(h) = W_ref (h / h_ref)^alpha`` (alpha = 1/7 over open
    ground, the usual engineering choice); 0 at and below the ground."""
    if ref_height_m <= 0.0:
        raise ValueError("expected ref_height_m > 0")
    if height_m <= 0.0:
        return 0.0
    return wind_ref_m_s * float((height_m / ref_height_m) ** exponent)


@dataclasses.dataclass(frozen=True)
class Gust:
    """A discrete 1-cosine gust (MIL-F-8785C Sec. 3.7.4) met at ``start_s``: it builds to
    ``velocity_ned_m_s`` over ``length_m`` flown through it at ``penetration_speed_m_s`` (the
    vehicle's speed relative to the gust front, taken as constant), holds for ``hold_s`` and
    dies away the same way (``hold_s = 0``: the full 1-cosine; ``inf``, the default: it stays,
    as the standard defines it)."""

    start_s: float = schema.spec(ge=0.0)
    velocity_ned_m_s: tuple[float, float, float] = schema.spec(ge=-20.0, le=20.0)
    length_m: float = schema.spec(gt=0.0, le=1000.0)
    penetration_speed_m_s: float = schema.spec(gt=0.0, le=50.0)
    hold_s: float = schema.spec(math.inf, ge=0.0)

    def scale(self, time_s: float) -> float:
        """The fraction of the gust's velocity blowing at ``time_s``, in [0, 1]."""
        x = (time_s - self.start_s) * self.penetration_speed_m_s
        rise = one_cosine_gust(x, 1.0, self.length_m)
        if math.isinf(self.hold_s):
            return rise
        fall_x = x - self.length_m - self.hold_s * self.penetration_speed_m_s
        return rise - one_cosine_gust(fall_x, 1.0, self.length_m)


@dataclasses.dataclass(frozen=True)
class WindField:
    """The moving air of a run (the scenario's ``[wind]`` table): a mean wind with a shear
    profile, Dryden turbulence and discrete gusts, summed, NED, m/s.

    - The mean wind blows *from* ``from_deg`` (clockwise from north) at ``speed_6m_m_s`` at
      6 m (20 ft, the standard's W20), at other heights by ``profile``: ``"uniform"``,
      ``"log"`` (:func:`log_profile`, roughness ``roughness_m``, default 0.15 ft, the
      standard's value for the terminal phases) or ``"power"`` (:func:`power_profile`
      referred to 6 m, exponent ``power_exponent``).
    - ``turbulence = "dryden"``: :class:`DrydenTurbulence` with the low-altitude intensities
      and scale lengths of ``speed_6m_m_s`` at ``turbulence_altitude_m`` (one altitude for the
      run: a tailsitter's hover spans a few metres of it), frozen turbulence carried past at
      ``turbulence_airspeed_m_s`` (default: the mean wind at 6 m, at least 1 m/s: a hovering
      vehicle's airspeed is the wind's), advanced every ``turbulence_step_s``. Its u is along
      the mean wind (toward where it blows), v to the right of that, w up. The rotational
      components (MIL-F-8785C's p_g, q_g, r_g) are left out: they are defined for forward
      flight along the body x axis with the span small against the scale lengths, and
      neither holds in hover.
    """

    speed_6m_m_s: float = schema.spec(0.0, ge=0.0, le=30.0)
    from_deg: float = schema.spec(0.0, ge=-360.0, le=360.0)
    profile: Literal["uniform", "log", "power"] = "uniform"
    roughness_m: float = schema.spec(0.15 * FT, gt=0.0, lt=6.0)
    power_exponent: float = schema.spec(1.0 / 7.0, gt=0.0, le=1.0)
    turbulence: Literal["none", "dryden"] = "none"
    turbulence_altitude_m: float = schema.spec(10.0, gt=0.0, le=300.0)
    turbulence_airspeed_m_s: float | None = schema.spec(None, gt=0.0, le=100.0)
    # At least the finest physics step, and the scenario asks for no finer than its own: the
    # plant meets the air at most once a physics step (today once a control tick), so a finer
    # turbulence step is only computed, never felt (1e-6 s made a 0.5 s flight take 23 s).
    turbulence_step_s: float = schema.spec(0.01, ge=1e-5, le=1.0)
    gusts: tuple[Gust, ...] = ()

    @property
    def is_still(self) -> bool:
        """No air moves anywhere, ever."""
        return self.speed_6m_m_s == 0.0 and not self.gusts

    @property
    def frozen_speed_m_s(self) -> float:
        """The speed the turbulence is carried past the vehicle at (T = L / V), m/s."""
        if self.turbulence_airspeed_m_s is not None:
            return self.turbulence_airspeed_m_s
        return max(self.speed_6m_m_s, 1.0)

    def mean_ned_m_s(self, height_m: float) -> NDArray[np.float64]:
        """The sheared mean wind at ``height_m`` above the ground, NED, m/s."""
        if self.profile == "log":
            speed = log_profile(
                height_m, self.speed_6m_m_s, ref_height_m=W20_HEIGHT_M, roughness_m=self.roughness_m
            )
        elif self.profile == "power":
            speed = power_profile(
                height_m, self.speed_6m_m_s, ref_height_m=W20_HEIGHT_M, exponent=self.power_exponent
            )
        else:
            speed = self.speed_6m_m_s
        heading = math.radians(self.from_deg)  # toward is the opposite way (exact at 0, 90 deg)
        toward: NDArray[np.float64] = -speed * np.array([math.cos(heading), math.sin(heading), 0.0])
        return toward


class WindSampler:
    """A :class:`WindField` over one run, with a steady uniform wind added: :meth:`at`.

    Stateful only through the turbulence, which advances on its own fixed step (to the last
    whole step at or before the time asked; times must not go back), so the air does not
    depend on how often it is asked. Seeded by :func:`tailsitter.seeding.stream`
    (``"wind.dryden"``), so no other random part of a run changes it; :meth:`reset` with a
    seed starts the turbulence of another realisation (a new episode of the same field).
    """

    def __init__(
        self, field: WindField, seed: int, steady_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ):
        self.field = field
        self._seed = seed
        self._steady = np.array(steady_ned_m_s, dtype=float)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Back to t = 0: the turbulence restarts from its seed's stream. ``seed`` replaces the
        seed for this and every later reset (None: keep the one it has, so a run that never
        passes one replays the turbulence of the seed it was built with, bit for bit)."""
        if seed is not None:
            if seed < 0:
                raise ValueError(f"the wind seed must be >= 0, got {seed}")
            self._seed = seed
        f = self.field
        self._steps = 0
        self._turbulence: DrydenTurbulence | None = None
        self._axes = np.zeros((3, 3))
        if f.turbulence == "dryden" and f.speed_6m_m_s > 0.0:
            parameters = DrydenParameters.low_altitude(f.turbulence_altitude_m, f.speed_6m_m_s)
            rng = stream(self._seed, "wind.dryden")
            self._turbulence = DrydenTurbulence(parameters, f.frozen_speed_m_s, f.turbulence_step_s, rng)
            heading = math.radians(f.from_deg)
            c, s = -math.cos(heading), -math.sin(heading)  # toward where it blows
            # Columns: u along the mean wind, v to its right, w up (NED down is -w).
            self._axes = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, -1.0]])
        self._uvw = self._turbulence.current() if self._turbulence is not None else (0.0, 0.0, 0.0)

    def mean_at(self, position_ned_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """The steady part of the air at ``position_ned_m``: the uniform wind and the sheared
        mean, without turbulence or gusts (what a flight computer can be told), NED, m/s."""
        mean: NDArray[np.float64] = self._steady + self.field.mean_ned_m_s(-float(position_ned_m[2]))
        return mean

    def at(self, time_s: float, position_ned_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """The air's velocity at ``time_s`` and ``position_ned_m`` (height -down), NED, m/s."""
        f = self.field
        wind = self.mean_at(position_ned_m)
        if self._turbulence is not None:
            target = math.floor(time_s / f.turbulence_step_s + 1e-9)
            while self._steps < target:
                self._uvw = self._turbulence.step()
                self._steps += 1
            wind = wind + mat_vec(self._axes, self._uvw)
        for gust in f.gusts:
            wind = wind + gust.scale(time_s) * np.array(gust.velocity_ned_m_s)
        return wind
