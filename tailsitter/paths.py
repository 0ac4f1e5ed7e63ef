"""Smooth reference paths in the longitudinal plane of Sec. IV (x forward, z UP), in m and s.

A path is a chain of segments, each a *velocity blend* followed by a *hold*: over ``ramp`` s
the velocity goes from the segment's incoming velocity v0 (the previous segment's final one)
to its target v1 along the quintic smoothstep

    v(tau) = v0 + (v1 - v0) s(u),  s(u) = 10 u^3 - 15 u^4 + 6 u^5,  u = tau / ramp,

then stays at v1 for the hold. Since s'(0) = s'(1) = s''(0) = s''(1) = 0, acceleration and
jerk are zero at both ends of every blend, so position, velocity, acceleration and jerk are
continuous everywhere along the chain: the trajectory generator's xd'' (Eqs. 43-44) exists and
is continuous, and so is the pitch command it produces. Position is the exact integral,
``p0 + v0 tau + (v1 - v0) ramp S(u)``, ``S(u) = 5u^4/2 - 3u^5 + u^6`` (``S(1) = 1/2``: a
blend covers the mean of its two speeds times its time). The peak acceleration of a blend is
``15/8 |v1 - v0| / ramp``.

Segments are frozen dataclasses whose fields map one to one onto a TOML array of tables,
``[[path.segments]]`` with ``kind = "climb"``, ``rate_m_s = 0.5``, ... (see
:func:`segment_from_table`). Kinds: ``hover``, ``climb``, ``descent``, ``transition``
(vertical to level), ``level``, ``pull_up`` (level to climbing) and ``transition_back``
(forward flight to vertical). Each kind checks that
it starts from a velocity it can continue smoothly (a transition starts vertical, a level
segment starts level, ...). Before t = 0 and after the last segment the path moves at its
start and final velocity (at rest: it holds its position).
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailsitter import schema
from tailsitter.errors import FieldError

# Velocities this close to zero (m/s) count as zero when a segment checks where it starts.
_AT_REST_M_S = 1e-9


@dataclasses.dataclass(frozen=True, slots=True)
class PathSample:
    """The desired state at ``time_s``: (x, z) components, z up; m, m/s, m/s^2, m/s^3."""

    time_s: float
    position_m: tuple[float, float]
    velocity_m_s: tuple[float, float]
    acceleration_m_s2: tuple[float, float]
    jerk_m_s3: tuple[float, float]


class ReferencePath(Protocol):
    """What a trajectory follower needs: the desired state at any time."""

    @property
    def duration_s(self) -> float: ...

    def sample(self, time_s: float) -> PathSample: ...


def _check_bounds(obj: Any) -> None:
    """The ``schema.spec`` bounds of every float field, checked on direct construction too."""
    for field in dataclasses.fields(obj):
        value = getattr(obj, field.name)
        if not isinstance(value, float | int) or isinstance(value, bool):
            continue
        meta = field.metadata
        ok = math.isfinite(value)
        ok = ok and (meta.get("gt") is None or value > meta["gt"])
        ok = ok and (meta.get("ge") is None or value >= meta["ge"])
        ok = ok and (meta.get("lt") is None or value < meta["lt"])
        ok = ok and (meta.get("le") is None or value <= meta["le"])
        if not ok:
            wanted = schema.bounds_text(field) or "finite"
            raise FieldError(field.name, f"expected a number {wanted}, got {value!r}")


@dataclasses.dataclass(frozen=True)
class _Plan:
    """A segment resolved against its incoming velocity: blend to ``target`` then hold."""

    target_m_s: tuple[float, float]
    ramp_s: float
    hold_s: float


def _need_ramp(ramp_s: float, v0: tuple[float, float], v1: tuple[float, float]) -> None:
    if ramp_s == 0.0 and math.dist(v0, v1) > _AT_REST_M_S:
        raise FieldError(
            "ramp_s",
            f"the segment arrives at {v0[0]:.3g}, {v0[1]:.3g} m/s and must reach "
            f"{v1[0]:.3g}, {v1[1]:.3g} m/s: it needs a ramp_s > 0",
        )


def _must_be_vertical(kind: str, v0: tuple[float, float]) -> None:
    if abs(v0[0]) > _AT_REST_M_S:
        raise FieldError(
            "kind",
            f"a {kind} segment starts from hover or vertical flight, not at {v0[0]:.3g} m/s forward",
        )


def _must_be_level(kind: str, v0: tuple[float, float]) -> None:
    if abs(v0[1]) > _AT_REST_M_S:
        raise FieldError(
            "kind", f"a {kind} segment starts from level flight, not at {v0[1]:.3g} m/s vertical"
        )


def _hold_for(distance_m: float, ramp_distance_m: float, speed_m_s: float, key: str) -> float:
    if distance_m < ramp_distance_m - 1e-9:
        raise FieldError(key, f"{distance_m:g} m is shorter than the {ramp_distance_m:.4g} m the ramp covers")
    return max(distance_m - ramp_distance_m, 0.0) / speed_m_s


@dataclasses.dataclass(frozen=True)
class Hover:
    """Hold position for ``duration_s``, after coming to rest over ``ramp_s`` (0: arrive at rest)."""

    kind: ClassVar[str] = "hover"
    duration_s: float = schema.spec(ge=0.0, doc="time held at rest after the ramp, s")
    ramp_s: float = schema.spec(0.0, ge=0.0, doc="time to come to rest, s")

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        _need_ramp(self.ramp_s, v0, (0.0, 0.0))
        return _Plan((0.0, 0.0), self.ramp_s, self.duration_s)


@dataclasses.dataclass(frozen=True)
class Climb:
    """Vertical climb at ``rate_m_s``, reached over ``ramp_s``; ``height_m`` includes the ramp."""

    kind: ClassVar[str] = "climb"
    rate_m_s: float = schema.spec(gt=0.0, doc="climb rate, m/s")
    height_m: float = schema.spec(gt=0.0, doc="height gained in this segment, m")
    ramp_s: float = schema.spec(0.0, ge=0.0, doc="time to reach the rate, s")

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        _must_be_vertical(self.kind, v0)
        target = (0.0, self.rate_m_s)
        _need_ramp(self.ramp_s, v0, target)
        ramp_height = 0.5 * (v0[1] + self.rate_m_s) * self.ramp_s
        return _Plan(target, self.ramp_s, _hold_for(self.height_m, ramp_height, self.rate_m_s, "height_m"))


@dataclasses.dataclass(frozen=True)
class Descent:
    """Vertical descent at ``rate_m_s`` (positive down), reached over ``ramp_s``;
    ``height_m`` (the height lost) includes the ramp."""

    kind: ClassVar[str] = "descent"
    rate_m_s: float = schema.spec(gt=0.0, doc="descent rate, m/s, positive")
    height_m: float = schema.spec(gt=0.0, doc="height lost in this segment, m")
    ramp_s: float = schema.spec(0.0, ge=0.0, doc="time to reach the rate, s")

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        _must_be_vertical(self.kind, v0)
        target = (0.0, -self.rate_m_s)
        _need_ramp(self.ramp_s, v0, target)
        ramp_height = -0.5 * (v0[1] - self.rate_m_s) * self.ramp_s
        return _Plan(target, self.ramp_s, _hold_for(self.height_m, ramp_height, self.rate_m_s, "height_m"))


@dataclasses.dataclass(frozen=True)
class Transition:
    """Vertical (hover, climb or descent) to level flight at ``speed_m_s`` over ``duration_s``.

    The vertical speed blends to zero while the forward speed blends up, on the same
    smoothstep: the flight path turns from vertical to level, gaining ``v0z duration / 2`` of
    height and ``speed duration / 2`` of distance.
    """

    kind: ClassVar[str] = "transition"
    speed_m_s: float = schema.spec(gt=0.0, doc="level flight speed reached, m/s")
    duration_s: float = schema.spec(gt=0.0, doc="time of the transition, s")

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        _must_be_vertical(self.kind, v0)
        return _Plan((self.speed_m_s, 0.0), self.duration_s, 0.0)


@dataclasses.dataclass(frozen=True)
class Level:
    """Level flight at ``speed_m_s``, reached over ``ramp_s``; ``distance_m`` includes the ramp."""

    kind: ClassVar[str] = "level"
    speed_m_s: float = schema.spec(gt=0.0, doc="forward speed, m/s")
    distance_m: float = schema.spec(gt=0.0, doc="distance flown in this segment, m")
    ramp_s: float = schema.spec(0.0, ge=0.0, doc="time to reach the speed, s")

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        _must_be_level(self.kind, v0)
        target = (self.speed_m_s, 0.0)
        _need_ramp(self.ramp_s, v0, target)
        ramp_distance = 0.5 * (v0[0] + self.speed_m_s) * self.ramp_s
        hold = _hold_for(self.distance_m, ramp_distance, self.speed_m_s, "distance_m")
        return _Plan(target, self.ramp_s, hold)


@dataclasses.dataclass(frozen=True)
class PullUp:
    """From level flight, start climbing at ``climb_rate_m_s`` over ``duration_s``, keeping the
    forward speed: the flight path turns up by ``atan(climb rate / speed)``.

    The way into a :class:`TransitionBack` for a wing whose drag alone cannot brake it (see
    :data:`FIGURE7_SEGMENTS`): climbing, gravity does the braking."""

    kind: ClassVar[str] = "pull_up"
    climb_rate_m_s: float = schema.spec(gt=0.0, doc="vertical speed reached, m/s")
    duration_s: float = schema.spec(gt=0.0, doc="time to reach it, s")

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        _must_be_level(self.kind, v0)
        if v0[0] <= _AT_REST_M_S:
            raise FieldError("kind", "a pull_up segment starts from forward flight")
        return _Plan((v0[0], self.climb_rate_m_s), self.duration_s, 0.0)


@dataclasses.dataclass(frozen=True)
class TransitionBack:
    """Forward flight back to vertical over ``duration_s``: the forward speed blends to zero
    (the "slide" of Fig. 8), covering ``v0x duration / 2``, while the vertical speed blends
    to ``vertical_speed_m_s`` (z up; 0: to hover). Left out, the vertical speed is kept: after
    a :class:`PullUp` the aircraft ends in a vertical climb."""

    kind: ClassVar[str] = "transition_back"
    duration_s: float = schema.spec(gt=0.0, doc="time of the transition, s")
    vertical_speed_m_s: float | None = schema.spec(
        None, doc="vertical speed at the end, m/s, z up (default: the incoming one)"
    )

    def __post_init__(self) -> None:
        _check_bounds(self)

    def plan(self, v0: tuple[float, float]) -> _Plan:
        if v0[0] <= _AT_REST_M_S:
            raise FieldError("kind", "a transition_back segment starts from forward flight")
        w1 = v0[1] if self.vertical_speed_m_s is None else self.vertical_speed_m_s
        return _Plan((0.0, w1), self.duration_s, 0.0)


Segment = Hover | Climb | Descent | Transition | Level | PullUp | TransitionBack

SEGMENT_KINDS: Mapping[str, type[Segment]] = MappingProxyType(
    {cls.kind: cls for cls in (Hover, Climb, Descent, Transition, Level, PullUp, TransitionBack)}
)


def segment_from_table(table: Mapping[str, Any]) -> Segment:
    """A segment from a TOML table ``{kind = "...", ...}``; a :class:`FieldError` on bad input."""
    kind = table.get("kind")
    if not isinstance(kind, str) or kind not in SEGMENT_KINDS:
        known = ", ".join(SEGMENT_KINDS)
        raise FieldError("kind", f"unknown segment kind {kind!r}; expected one of: {known}")
    rest = {k: v for k, v in table.items() if k != "kind"}
    return schema.build(SEGMENT_KINDS[kind], rest)


def segment_as_table(segment: Segment) -> dict[str, Any]:
    """The inverse of :func:`segment_from_table`."""
    return {"kind": segment.kind, **schema.as_table(segment)}


# Quintic smoothstep and its integral, derivatives (u in [0, 1]).
def _s(u: float) -> float:
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def _s_integral(u: float) -> float:
    return u**4 * (2.5 + u * (-3.0 + u))


def _s_prime(u: float) -> float:
    return 30.0 * u * u * (1.0 - u) * (1.0 - u)


def _s_second(u: float) -> float:
    return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)


@dataclasses.dataclass(frozen=True)
class _Piece:
    start_s: float
    ramp_s: float
    hold_s: float
    p0: tuple[float, float]
    v0: tuple[float, float]
    v1: tuple[float, float]

    @property
    def end_s(self) -> float:
        return self.start_s + self.ramp_s + self.hold_s

    def position_at_end(self) -> tuple[float, float]:
        total = self.ramp_s + self.hold_s
        return (
            self.p0[0]
            + self.v0[0] * self.ramp_s
            + 0.5 * (self.v1[0] - self.v0[0]) * self.ramp_s
            + self.v1[0] * (total - self.ramp_s),
            self.p0[1]
            + self.v0[1] * self.ramp_s
            + 0.5 * (self.v1[1] - self.v0[1]) * self.ramp_s
            + self.v1[1] * (total - self.ramp_s),
        )

    def sample(self, time_s: float) -> PathSample:
        tau = time_s - self.start_s
        (px, pz), (ux, uz), (wx, wz) = self.p0, self.v0, self.v1
        dx, dz = wx - ux, wz - uz
        T = self.ramp_s
        if tau < T:
            u = tau / T
            s, S, ds, dds = _s(u), _s_integral(u), _s_prime(u) / T, _s_second(u) / (T * T)
            return PathSample(
                time_s,
                (px + ux * tau + dx * T * S, pz + uz * tau + dz * T * S),
                (ux + dx * s, uz + dz * s),
                (dx * ds, dz * ds),
                (dx * dds, dz * dds),
            )
        after = tau - T
        return PathSample(
            time_s,
            (px + ux * T + 0.5 * dx * T + wx * after, pz + uz * T + 0.5 * dz * T + wz * after),
            (wx, wz),
            (0.0, 0.0),
            (0.0, 0.0),
        )


@dataclasses.dataclass(frozen=True)
class LongitudinalPath:
    """A chain of segments from ``start_m`` (x, z), starting at ``start_velocity_m_s`` at t = 0.

    Continuous in position, velocity, acceleration and jerk (see the module notes). Picklable.
    """

    segments: tuple[Segment, ...]
    start_m: tuple[float, float] = (0.0, 0.0)
    start_velocity_m_s: tuple[float, float] = (0.0, 0.0)
    _pieces: tuple[_Piece, ...] = dataclasses.field(init=False, repr=False, compare=False)
    _starts: tuple[float, ...] = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.segments:
            raise FieldError("segments", "a path needs at least one segment")
        pieces = []
        t, p, v = 0.0, tuple(self.start_m), tuple(self.start_velocity_m_s)
        for i, segment in enumerate(self.segments):
            try:
                plan = segment.plan((v[0], v[1]))
            except FieldError as error:
                raise FieldError(f"segments[{i}].{error.key}", error.message) from None
            piece = _Piece(t, plan.ramp_s, plan.hold_s, (p[0], p[1]), (v[0], v[1]), plan.target_m_s)
            pieces.append(piece)
            t, p, v = piece.end_s, piece.position_at_end(), plan.target_m_s
        object.__setattr__(self, "_pieces", tuple(pieces))
        object.__setattr__(self, "_starts", tuple(pc.start_s for pc in pieces))

    @property
    def duration_s(self) -> float:
        return self._pieces[-1].end_s

    def segment_spans(self) -> tuple[tuple[str, float, float], ...]:
        """(kind, start time, end time) of every segment, s."""
        return tuple(
            (seg.kind, pc.start_s, pc.end_s) for seg, pc in zip(self.segments, self._pieces, strict=True)
        )

    def junction_times(self) -> tuple[float, ...]:
        """Every time where one blend or hold meets the next, s (for continuity checks)."""
        times = []
        for pc in self._pieces:
            times.append(pc.start_s)
            if pc.ramp_s > 0.0 and pc.hold_s > 0.0:
                times.append(pc.start_s + pc.ramp_s)
        times.append(self.duration_s)
        return tuple(times)

    def sample(self, time_s: float) -> PathSample:
        """The desired state at ``time_s``; beyond the ends, constant-velocity extrapolation."""
        if time_s < 0.0:
            (px, pz), (vx, vz) = self.start_m, self.start_velocity_m_s
            return PathSample(time_s, (px + vx * time_s, pz + vz * time_s), (vx, vz), (0.0, 0.0), (0.0, 0.0))
        i = bisect.bisect_right(self._starts, time_s) - 1
        piece = self._pieces[i]
        if time_s > piece.end_s:  # after the last segment: hold its final velocity
            (px, pz), (vx, vz) = piece.position_at_end(), piece.v1
            after = time_s - piece.end_s
            return PathSample(time_s, (px + vx * after, pz + vz * after), (vx, vz), (0.0, 0.0), (0.0, 0.0))
        return piece.sample(time_s)

    def sample_arrays(self, times_s: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """:meth:`sample` at many times, vectorised: arrays ``x_m``, ``z_m``, ``x_dot_m_s``,
        ``z_dot_m_s``, ``x_ddot_m_s2``, ``z_ddot_m_s2``, ``x_dddot_m_s3``, ``z_dddot_m_s3``."""
        t = np.asarray(times_s, dtype=float).ravel()
        starts = np.asarray(self._starts)
        i = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self._pieces) - 1)
        table = np.array([(pc.start_s, pc.ramp_s, pc.hold_s, *pc.p0, *pc.v0, *pc.v1) for pc in self._pieces])
        t0, ramp, _, px, pz, ux, uz, wx, wz = table[i].T
        first = self._pieces[0]
        last = self._pieces[-1]
        before = t < 0.0
        # Before t = 0: the start at its velocity; after the end: the final state, coasting.
        end_x, end_z = last.position_at_end()
        after = t > last.end_s
        t0 = np.where(before, 0.0, np.where(after, last.end_s, t0))
        ramp = np.where(before | after, 0.0, ramp)
        px = np.where(before, first.p0[0], np.where(after, end_x, px))
        pz = np.where(before, first.p0[1], np.where(after, end_z, pz))
        ux = np.where(before, first.v0[0], np.where(after, last.v1[0], ux))
        uz = np.where(before, first.v0[1], np.where(after, last.v1[1], uz))
        wx = np.where(before, first.v0[0], np.where(after, last.v1[0], wx))
        wz = np.where(before, first.v0[1], np.where(after, last.v1[1], wz))
        tau = t - t0
        blending = tau < ramp
        safe_ramp = np.where(ramp > 0.0, ramp, 1.0)
        u = np.where(blending, tau / safe_ramp, 1.0)
        s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
        big_s = u**4 * (2.5 + u * (-3.0 + u))
        ds = 30.0 * u * u * (1.0 - u) ** 2 / safe_ramp
        dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / safe_ramp**2
        hold_time = np.where(blending, 0.0, tau - ramp)
        big_s = np.where(blending, big_s, 0.5)
        ds = np.where(blending, ds, 0.0)
        dds = np.where(blending, dds, 0.0)
        tau_ramp = np.where(blending, tau, ramp)
        out: dict[str, NDArray[np.float64]] = {}
        for name, p0, v0, v1 in (("x", px, ux, wx), ("z", pz, uz, wz)):
            dv = v1 - v0
            out[f"{name}_m"] = p0 + v0 * tau_ramp + dv * ramp * big_s + v1 * hold_time
            out[f"{name}_dot_m_s"] = v0 + dv * s
            out[f"{name}_ddot_m_s2"] = dv * ds
            out[f"{name}_dddot_m_s3"] = dv * dds
        return out


def path_from_tables(
    tables: Sequence[Mapping[str, Any]],
    start_m: tuple[float, float] = (0.0, 0.0),
    start_velocity_m_s: tuple[float, float] = (0.0, 0.0),
) -> LongitudinalPath:
    """A path from TOML segment tables; errors name the segment: ``segments[2].height_m``."""
    segments = []
    for i, table in enumerate(tables):
        try:
            segments.append(segment_from_table(table))
        except FieldError as error:
            raise FieldError(f"segments[{i}].{error.key}", error.message) from None
    return LongitudinalPath(tuple(segments), start_m, start_velocity_m_s)


# --- the flight of Fig. 7, scaled to the Pogo -------------------------------------------------

FIGURE7_CRUISE_SPEED_M_S = 10.0
"""Level-flight speed of the Fig. 7 path for the Pogo, m/s.

Lift = weight, ``1/2 rho V^2 S CL = m g`` (0.35 kg, 0.2387 m^2, rho = 1.225 kg/m^3), gives
V = 7.7 m/s at CL = 0.4, 8.8 m/s at CL = 0.3 and, at 10 m/s, CL = 0.235 (alpha = 2.1 deg on
the NACA 0012). Why not slower: past stall the NACA 0012 lifts again (CL 0.28 at 13 deg rising
to 1.09 at 45 deg), and the point mass can trim there too, wherever ``CL + CD tan(alpha)``
(lift plus the thrust's lift in a level trim) reaches the weight. That sum has a local minimum
0.281 at 13 deg, so below ``sqrt(2 m g / (rho S 0.281)) = 9.1 m/s`` a stalled trim exists
beside the attached one, and a tip-over from the vertical, which comes down through the high
angles, stops on it (at 8 m/s: alpha 14.8 deg, thrust 1.7 N, half the weight, instead of
3.3 deg and 0.09 N). Above 9.1 m/s only the attached trim is left: the aircraft falls off the
stalled branch onto it during the transition, and that is the sudden thrust drop of Fig. 8.
The paper's vehicle was heavier (its Fig. 7 thrust, 4-18 N, is 1-5 times the Pogo's 3.4 N
weight); its speeds are not stated.
"""

FIGURE7_SEGMENTS: tuple[Segment, ...] = (
    Hover(duration_s=5.0),  # 0-5 s at z = 0
    Climb(rate_m_s=0.4, height_m=32.0, ramp_s=4.0),  # 5-87 s, to z = 32 m
    Transition(speed_m_s=FIGURE7_CRUISE_SPEED_M_S, duration_s=16.0),  # 87-103 s: +3.2, +80 m
    Level(speed_m_s=FIGURE7_CRUISE_SPEED_M_S, distance_m=600.0),  # 103-163 s at z = 35.2 m
    PullUp(climb_rate_m_s=1.5, duration_s=4.0),  # 163-167 s: +3 m, +40 m
    TransitionBack(duration_s=10.0),  # 167-177 s, the slide, still climbing: +15 m, +50 m
    Hover(duration_s=5.0, ramp_s=4.0),  # 177-186 s: the stop adds 3 m, to z = 56.2 m
    Descent(rate_m_s=0.4, height_m=55.4, ramp_s=4.0),  # 186-326.5 s, to z = 0.8 m
    Hover(duration_s=19.5, ramp_s=4.0),  # 326.5-350 s: the stop covers the last 0.8 m
)
"""Climb, level flight and descent like Fig. 7: 350 s, 600 m of level flight, up to 56 m.

Climb and descent at 0.4 m/s; the transition to level flight takes 16 s (peak acceleration
15/8 * 10 / 16 = 1.2 m/s^2). The way back is a pull-up, not a level deceleration: between
10 and 5 m/s the NACA 0012 wing has L/D 28-57, so its drag can brake the Pogo by only
``g CD / CL = 0.17-0.35 m/s^2``; a level deceleration any faster makes Eqs. 43-46 ask for thrust
pointing backwards (theta_c near +-pi) while the wing still flies, and pitching up at 10 m/s
balloons the aircraft (q S CL_max = 14 N against a 3.4 N weight): the generator cannot track
it (a level 20 s deceleration diverges). Climbing at 1.5 m/s, gravity brakes it: the
tangential deceleration available, ``D/m + g sin(gamma)``, grows from 1.8 m/s^2 at 10 m/s
to 3 m/s^2 at 5 m/s (``g sin(gamma) = 9.81 * 1.5 / 5.2 = 2.8``), where the blend asks its
peak 15/8 * 10 / 10 = 1.9 m/s^2. The paper does not say how its vehicle slowed down (a
draggier section or a heavier vehicle at a higher cruise CL brakes better); its Fig. 7e axis
spans 0-60 m, which this path stays within.
"""


def figure7_path() -> LongitudinalPath:
    """The Fig. 7 flight for the Pogo: :data:`FIGURE7_SEGMENTS` from (0, 0) at rest."""
    return LongitudinalPath(FIGURE7_SEGMENTS)


def figure8_windows(path: LongitudinalPath, margin_s: float = 8.0) -> tuple[tuple[float, float], ...]:
    """The time windows of Fig. 8: each transition of ``path`` with ``margin_s`` either side
    (a pull-up and the transition back that follows it make one window)."""
    windows: list[tuple[float, float]] = []
    joined = ("pull_up", "transition_back")
    previous = ""
    for kind, start, end in path.segment_spans():
        if kind == "transition" or (kind in joined and previous not in joined):
            windows.append((start - margin_s, end + margin_s))
        elif kind in joined:
            windows[-1] = (windows[-1][0], end + margin_s)
        previous = kind
    return tuple(windows)
