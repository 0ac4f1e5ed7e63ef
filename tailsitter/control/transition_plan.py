"""How the 6-DOF policy crosses the corridor's gaps: dashes timed from the corridor.

Where a path's airspeed passes through a gap of the transition corridor
(:mod:`tailsitter.aero.corridor`: no steady flight within the limits between the fastest
nose-high flight on the thrust, ``V_A``, and the slowest wing-borne one, ``V_B``, on the
path's flight-path angle), the vehicle cannot follow the path's slow change of speed: there
is no attitude at which it holds those speeds. It crosses the gap in a dash instead, a
tip-over (``V_A`` to ``V_B``) or a flare (``V_B`` to ``V_A``):

- while the path's airspeed lies in the gap, over the window ``[t0, t1]``, the reference's
  along-track speed holds the path's speed at the gap's end it came from, ramps on the
  quintic smoothstep to the speed at the other end in ``tau``, then holds that;
- ``tau`` is the pitch change between the two branch ends' steady flights at the crossing
  pitch rate: the manoeuvre takes what the attitude loop needs to turn the vehicle from one
  branch to the other, and no more;
- the dash starts at the time that leaves no offset at ``t1``: the reference lags the path
  before the dash by as much as it leads it after (the offset is the least there is for a
  ramp of length ``tau`` across a gap of that width, ``dV (T - tau) / 8`` for a path
  crossing it linearly in ``T``).

Everything follows from the corridor and the path: the times, the speeds, the pitches at
either end (what the dash ramps between) and the length. The height follows the path. Branch
ends are taken on a few flight-path angles (every ``GAMMA_STEP_DEG`` that the path's
windows need) and interpolated in between.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from collections.abc import Callable

import numpy as np

from tailsitter.aero.corridor import GapEnds
from tailsitter.aero.trim import SteadyFlight
from tailsitter.errors import FieldError
from tailsitter.paths import LongitudinalPath, PathSample

GAMMA_STEP_DEG = 10.0  # the flight-path angles the branch ends are computed on
SAMPLE_S = 0.01  # the grid the path is searched on for its windows
MIN_GAP_SPEED_M_S = 2.0  # below this no gap begins (a hover branch always exists there)
BLEND_S = 1.5  # the reference blends into a dash's hold over this long
ROW_STEP_M_S, ROW_TOP_M_S = 1.0, 15.0  # the speeds steady flights are tabled at


@dataclasses.dataclass(frozen=True)
class Branches:
    """The gap's ends interpolated at one flight-path angle: speeds (m/s) and pitches (rad)."""

    thrust_speed_m_s: float
    thrust_pitch_rad: float
    wing_speed_m_s: float
    wing_pitch_rad: float


def _interpolate(a: GapEnds, b: GapEnds, gamma: float) -> Branches:
    k = (gamma - a.flight_path_rad) / (b.flight_path_rad - a.flight_path_rad)

    def mix(u: float, v: float) -> float:
        return u + k * (v - u)

    return Branches(
        mix(a.thrust_borne.speed_m_s, b.thrust_borne.speed_m_s),
        mix(a.thrust_borne.pitch_rad, b.thrust_borne.pitch_rad),
        mix(a.wing_borne.speed_m_s, b.wing_borne.speed_m_s),
        mix(a.wing_borne.pitch_rad, b.wing_borne.pitch_rad),
    )


class BranchTable:
    """Gap ends on a grid of flight-path angles, computed as needed, interpolated between;
    and the steady flights themselves (:meth:`steady`), on the same grid of climbs."""

    def __init__(
        self,
        ends: Callable[[float], GapEnds | None],
        flights: Callable[[float, float], SteadyFlight | None] | None = None,
    ):
        self._ends = ends
        self._flights = flights
        self._cache: dict[int, GapEnds | None] = {}
        self._rows: dict[int, tuple[tuple[float, ...], tuple[tuple[float, float], ...]]] = {}

    def _at(self, index: int) -> GapEnds | None:
        if index not in self._cache:
            self._cache[index] = self._ends(math.radians(index * GAMMA_STEP_DEG))
        return self._cache[index]

    def at(self, gamma_rad: float) -> Branches | None:
        """The branches at ``gamma_rad``; None where either neighbouring angle has no gap."""
        position = math.degrees(gamma_rad) / GAMMA_STEP_DEG
        low = math.floor(position)
        a, b = self._at(low), self._at(low + 1)
        if a is None or b is None:
            return None
        return _interpolate(a, b, gamma_rad)

    def _row(self, index: int) -> tuple[tuple[float, ...], tuple[tuple[float, float], ...]]:
        """The steady flights on the grid's climb ``index``: speeds (m/s, every ``ROW_STEP_M_S``
        where one lies within the limits) and their (alpha, pitch), rad."""
        if index not in self._rows:
            speeds, found = [], []
            if self._flights is not None:
                gamma = math.radians(index * GAMMA_STEP_DEG)
                for v in np.arange(0.0, ROW_TOP_M_S + 1e-9, ROW_STEP_M_S):
                    f = self._flights(gamma, float(v))
                    if f is not None:
                        speeds.append(float(v))
                        found.append((f.alpha_rad, f.pitch_rad))
            self._rows[index] = (tuple(speeds), tuple(found))
        return self._rows[index]

    def steady(self, gamma_rad: float, speed_m_s: float) -> tuple[float, float] | None:
        """The (alpha, pitch) of the steady flight at ``speed_m_s`` on ``gamma_rad``, rad:
        interpolated between the grid's climbs and its speeds where both neighbours have one
        within the limits; None in a gap, or without the model."""
        position = math.degrees(gamma_rad) / GAMMA_STEP_DEG
        low = math.floor(position)
        k = position - low
        out = []
        for index in (low, low + 1):
            speeds, found = self._row(index)
            i = bisect.bisect_right(speeds, speed_m_s)
            if i == 0 or i == len(speeds) or speeds[i] - speeds[i - 1] > ROW_STEP_M_S * 1.5:
                return None
            u = (speed_m_s - speeds[i - 1]) / (speeds[i] - speeds[i - 1])
            (a0, p0), (a1, p1) = found[i - 1], found[i]
            out.append((a0 + u * (a1 - a0), p0 + u * (p1 - p0)))
        (a, p), (b, q) = out
        return a + k * (b - a), p + k * (q - p)

    def gap_free_climb_rad(self) -> float:
        """The least climb of the grid (from 20 deg up) at which the corridor has no gap, rad."""
        index = 2
        while index * GAMMA_STEP_DEG < 90.0 and self._at(index) is not None:
            index += 1
        return math.radians(min(index * GAMMA_STEP_DEG, 80.0))

    @property
    def computed(self) -> tuple[GapEnds, ...]:
        return tuple(e for _, e in sorted(self._cache.items()) if e is not None)


@dataclasses.dataclass(frozen=True)
class Crossing:
    """A dash across a gap (see the module docstring): times in s, speeds in m/s, pitches in rad;
    ``forward`` for a tip-over (thrust-borne to wing-borne), else a pull-up. ``profile`` is the
    reference's along-track (time, x, speed, acceleration) over the window, on the plan's grid."""

    forward: bool
    window_s: tuple[float, float]
    start_s: float
    duration_s: float
    pitch_rad: tuple[float, float]  # the branch ends' pitches: from, to
    exit_speed_m_s: float  # the airspeed of the branch the dash aims at
    climb_rad: float  # a pull-up's climb, where the corridor has no gap (0 for a tip-over)
    profile: tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], tuple[float, ...]] = (
        dataclasses.field(repr=False)
    )

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    def pitch_at(self, time_s: float, from_rad: float | None = None) -> tuple[float, float]:
        """The dash's pitch command and its rate at ``time_s``, rad and rad/s: from ``from_rad``
        (default: the branch end's) to the other branch end's on the smoothstep."""
        u = min(max((time_s - self.start_s) / self.duration_s, 0.0), 1.0)
        a, b = self.pitch_rad
        a = a if from_rad is None else from_rad
        return a + (b - a) * _s(u), (b - a) * _ds(u) / self.duration_s

    def x_at(self, time_s: float) -> tuple[float, float, float]:
        """The shaped reference along x inside the window: position, speed, acceleration."""
        t, x, v, a = self.profile
        return (
            float(np.interp(time_s, t, x)),
            float(np.interp(time_s, t, v)),
            float(np.interp(time_s, t, a)),
        )


def _shaped(
    times: np.ndarray, v_path: np.ndarray, x_start: float, hold_from: float, start: float, tau: float
) -> tuple[np.ndarray, np.ndarray]:
    """Along-track speed and position over a window: the path's speed blended on the smoothstep
    into a hold of its value at ``hold_from`` (zero acceleration there: a reference that stops
    accelerating abruptly is overshot, and at the edge of a branch that is a fall), the hold, a
    smoothstep ramp of ``tau`` from ``start`` to the path's final speed, and that speed."""
    t0 = float(times[0])
    v_hold, v_end = float(np.interp(hold_from, times, v_path)), float(v_path[-1])
    v = np.empty_like(times)
    blend = times < hold_from
    u = (times[blend] - t0) / max(hold_from - t0, 1e-9)
    v[blend] = v_path[blend] + (v_hold - v_path[blend]) * (u**3 * (10.0 + u * (-15.0 + 6.0 * u)))
    rest = ~blend
    w = np.clip((times[rest] - start) / tau, 0.0, 1.0)
    v[rest] = v_hold + (v_end - v_hold) * (w**3 * (10.0 + w * (-15.0 + 6.0 * w)))
    x = x_start + np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(times))))
    return v, x


def _s(u: float) -> float:
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def _s_integral(u: float) -> float:
    return u**4 * (2.5 + u * (-3.0 + u))


def _ds(u: float) -> float:
    return 30.0 * u * u * (1.0 - u) * (1.0 - u)


def _dds(u: float) -> float:
    return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)


def plan_crossings(
    path: LongitudinalPath,
    branches: BranchTable,
    pitch_rate_rad_s: float,
    *,
    pull_up_speed_ratio: float = 1.25,
    wing_speed_ratio: float = 1.15,
    gravity_m_s2: float = 9.81,
) -> tuple[Crossing, ...]:
    """Every window of ``path`` in a gap of ``branches``, as a dash across it.

    A tip-over's window is where the path's airspeed is inside the gap. A pull-up's begins
    earlier, where the path slows through ``pull_up_speed_ratio`` times the wing-borne
    branch's speed (or where it began to slow, if it never flew that fast): the zoom needs the
    lift to spare that only speed gives (``n = ratio^2``), so the reference holds that speed
    until the zoom. A tip-over lasts the pitch change at
    ``pitch_rate_rad_s``; a pull-up that turn up to the gap-free climb, plus the time gravity
    along that climb takes to bleed the speed to the thrust-borne branch's.

    A window must leave the gap on the side it did not come in by (a path that slows into a
    gap and speeds out again, or ends in it, asks for a steady flight the vehicle has not got):
    a :class:`~tailsitter.errors.FieldError` says where.
    """
    times = np.arange(0.0, path.duration_s + SAMPLE_S, SAMPLE_S)
    s = path.sample_arrays(times)
    speed = np.hypot(s["x_dot_m_s"], s["z_dot_m_s"])
    gamma = np.arctan2(s["z_dot_m_s"], s["x_dot_m_s"])
    side = np.zeros(times.size, dtype=int)  # -1 below the gap, 0 inside, +1 above, 2 no gap here
    found: list[Branches | None] = []
    for i, (v, g) in enumerate(zip(speed, gamma, strict=True)):
        here = branches.at(float(g)) if v >= MIN_GAP_SPEED_M_S else None
        found.append(here)
        if here is None:
            side[i] = 2 if v >= MIN_GAP_SPEED_M_S else -1
        elif v <= here.thrust_speed_m_s:
            side[i] = -1
        elif v >= here.wing_speed_m_s:
            side[i] = 1
    crossings = []
    i = 0
    while i < times.size:
        if side[i] != 0:
            i += 1
            continue
        j = i
        while j < times.size and side[j] == 0:
            j += 1
        before, after = side[i - 1] if i > 0 else -1, side[j] if j < times.size else None
        if after == 2 or before == 2:  # the branches meet on one side: it is the one nearer in speed
            ends = found[j - 1] if after == 2 else found[i]
            assert ends is not None
            v = speed[j] if after == 2 else speed[i - 1]
            nearer = -1 if v < 0.5 * (ends.thrust_speed_m_s + ends.wing_speed_m_s) else 1
            before, after = (before, nearer) if after == 2 else (nearer, after)
        if after is None or after == before:
            where = f"{times[i]:.1f}-{times[j - 1]:.1f} s, {speed[i]:.1f}-{speed[j - 1]:.1f} m/s"
            raise FieldError(
                "reference.segments",
                f"the path flies inside the corridor's gap ({where}) and does not cross it: "
                "there is no steady flight at those speeds (see `tailsitter corridor`)",
            )
        forward = before == -1
        start, end = found[i - 1] or found[i], found[j] or found[j - 1]
        assert start is not None
        assert end is not None
        first = i - 1
        climb = 0.0 if forward else branches.gap_free_climb_rad()
        if forward:  # the dash ends with speed to spare over the wing-borne branch's slowest
            while j < times.size - 1 and speed[j] < wing_speed_ratio * end.wing_speed_m_s:
                j += 1
            pitches = (start.thrust_pitch_rad, end.wing_pitch_rad)
            tau = abs(pitches[1] - pitches[0]) / pitch_rate_rad_s
        else:
            # Back to where the path was that fast, or the fastest it was on its way down.
            while (
                first > 0
                and speed[first] < pull_up_speed_ratio * start.wing_speed_m_s
                and speed[first - 1] > speed[first]
            ):
                first -= 1
            pitches = (start.wing_pitch_rad, end.thrust_pitch_rad)
            turn = (climb - float(gamma[first])) / pitch_rate_rad_s
            tau = turn + (speed[first] - end.thrust_speed_m_s) / (gravity_m_s2 * math.sin(climb))
        tau = max(tau, 1e-3)
        lead = max(first - round(BLEND_S / SAMPLE_S), 0)  # the blend into the hold starts here
        window = times[lead : j + 1]
        v_path = s["x_dot_m_s"][lead : j + 1]
        x_start, x_end = float(s["x_m"][lead]), float(s["x_m"][j])
        t_hold, t1 = float(times[first]), float(window[-1])
        ts = t_hold
        if t1 - t_hold > tau:
            # No offset at the window's end: the start that makes the shaped x meet the path's there
            # (the offset falls as the start moves later for a tip-over, rises for a pull-up).
            lo, hi = t_hold, t1 - tau
            for _ in range(40):
                ts = 0.5 * (lo + hi)
                offset = _shaped(window, v_path, x_start, t_hold, ts, tau)[1][-1] - x_end
                if (offset > 0.0) == forward:
                    lo = ts
                else:
                    hi = ts
        else:  # the path itself crosses faster than the dash would
            tau = t1 - t_hold
        v, x = _shaped(window, v_path, x_start, t_hold, ts, tau)
        a = np.gradient(v, window)
        exit_speed = end.wing_speed_m_s * wing_speed_ratio if forward else end.thrust_speed_m_s
        crossings.append(
            Crossing(
                bool(forward),
                (float(window[0]), t1),
                float(ts),
                float(tau),
                pitches,
                exit_speed,
                climb,
                (tuple(window.tolist()), tuple(x.tolist()), tuple(v.tolist()), tuple(a.tolist())),
            )
        )
        i = j
    return tuple(crossings)


class CorridorReference:
    """A path with its along-track speed shaped through each crossing window (the height is
    the path's): what the 6-DOF generator tracks."""

    def __init__(self, path: LongitudinalPath, crossings: tuple[Crossing, ...]):
        self.path = path
        self.crossings = crossings

    @property
    def duration_s(self) -> float:
        return self.path.duration_s

    def crossing_at(self, time_s: float) -> Crossing | None:
        """The crossing whose window holds ``time_s``, if any."""
        for c in self.crossings:
            if c.window_s[0] <= time_s <= c.window_s[1]:
                return c
        return None

    def sample(self, time_s: float) -> PathSample:
        sample = self.path.sample(time_s)
        crossing = self.crossing_at(time_s)
        if crossing is None:
            return sample
        x, vx, ax = crossing.x_at(time_s)
        return dataclasses.replace(
            sample,
            position_m=(x, sample.position_m[1]),
            velocity_m_s=(vx, sample.velocity_m_s[1]),
            acceleration_m_s2=(ax, sample.acceleration_m_s2[1]),
        )
