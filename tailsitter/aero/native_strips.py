"""The full-envelope strip model's loads compiled with numba: :func:`segment_wrench` in native code.

The Python function :func:`tailsitter.aero.segments.segment_wrench` (with what it calls:
:func:`~tailsitter.aero.slipstream.slipstream_increment`,
:func:`~tailsitter.aero.slipstream.swirl_rate`, the section curves' ``coefficients_at`` of
:class:`~tailsitter.aero.sections.SheldahlKlimasSection` and
:class:`~tailsitter.aero.sections.GenericSection`, :func:`~tailsitter.aero.sections.beard_sigma`
and :func:`~tailsitter.aero.sections.cp_offset`) is the specification. The kernel repeats its
arithmetic operation for operation and in the same order, compiled without fastmath (so
without fused multiply-adds or reassociation), and calls the same C library for ``atan2`` and
``exp`` as CPython's :mod:`math` does; ``sqrt`` is correctly rounded on both sides. The loads
therefore agree bit for bit (``tests/test_native_strips.py``: 0 ULP over 10,000 random states
per section kind). Three details keep that true:

- Python's ``round`` rounds half to even and returns an int, whose float is +0.0 for 0; the
  kernel does both (``-0.0 - pi * 0`` stays -0.0 as in Python).
- ``min(a, b)`` returns ``a`` unless ``b < a``; the kernel keeps that order.
- The angle wraps (``math.remainder`` when ``|alpha| > pi``) are never taken: ``alpha`` comes
  from ``atan2``, whose result lies in ``[-pi, pi]`` (``math.pi`` is the float below pi and
  ``atan2`` returns at most it), so the kernel leaves them out.

Numbers come in as arrays (:func:`pack`): no Python object inside the compiled code, no state
kept between calls. Body axes (x nose, y right, z belly), SI units.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from tailsitter.aero import segments
from tailsitter.aero.sections import GenericSection, SheldahlKlimasSection
from tailsitter.aero.segments import SegmentModel

Wrench = tuple[float, float, float, float, float, float]
NO_FORCES = np.zeros((0, 3))  # strip_loads' "no strip forces wanted" (never written: it is empty)

ROW_WIDTH = 19  # the columns of SegmentModel.rows
SECTION_TABLE, SECTION_GENERIC = 0.0, 1.0  # SCALARS[KIND]

# Indices into the scalars array.
RHO, LIFT_SLOPE, CD0, DISC_AREA, TORQUE_PER_THRUST, SLAB_J, SPIN = 0, 1, 2, 3, 4, 5, 6
KIND, SEC_STALL, SEC_BLEND, GEN_LIFT_SLOPE, GEN_CD0, GEN_CN90 = 7, 8, 9, 10, 11, 12
FLAP_STALL, FLAP_BLEND = 13, 14
N_SCALARS = 15


class PackedStrips(NamedTuple):
    """Everything :func:`segment_wrench` reads from a :class:`SegmentModel`, as float64 arrays.

    ``rows``: (strips, 19), ``SegmentModel.rows``. ``scalars``: (15,), indexed by the module's
    constants (rho kg/m^3, lift slope 1/rad, CD(0), disc area m^2, torque per thrust m, slab
    second moment m^4, spin direction, the section kind and its parameters, the flap stall rad
    and blend rate 1/rad). ``lift_knots``/``drag_knots`` (rad, 0..pi) and
    ``lift_coefficients``/``drag_coefficients`` ((knots - 1, 4), the cubics' c0..c3) are the
    NACA 0012 tables, empty for the generic section.
    """

    rows: NDArray[np.float64]
    scalars: NDArray[np.float64]
    lift_knots: NDArray[np.float64]
    lift_coefficients: NDArray[np.float64]
    drag_knots: NDArray[np.float64]
    drag_coefficients: NDArray[np.float64]


def pack(model: SegmentModel) -> PackedStrips:
    """The model's numbers for the kernel; raises ``TypeError`` for a section kind it lacks."""
    scalars = np.zeros(N_SCALARS)
    scalars[RHO] = model.rho
    scalars[LIFT_SLOPE] = model.lift_slope
    scalars[CD0] = model.zero_lift_drag
    scalars[DISC_AREA] = model.disc_area_m2
    scalars[TORQUE_PER_THRUST] = model.torque_per_thrust_m
    scalars[SLAB_J] = model.slab_second_moment_m4
    scalars[SPIN] = float(model.spin_direction)  # float(+-1) * x is exact, as int * float is
    scalars[FLAP_STALL] = segments.FLAP_STALL_RAD
    scalars[FLAP_BLEND] = segments.FLAP_BLEND_PER_RAD
    section = model.section
    empty, empty4 = np.zeros(0), np.zeros((0, 4))
    if type(section) is SheldahlKlimasSection:  # exactly: a subclass may change the formulas
        scalars[KIND] = SECTION_TABLE
        scalars[SEC_STALL] = section.stall_angle_rad
        scalars[SEC_BLEND] = section.blend_rate_per_rad
        tables = (
            np.array(section.lift.knots_rad, dtype=np.float64),
            np.array(section.lift.coefficients, dtype=np.float64).reshape(-1, 4),
            np.array(section.drag.knots_rad, dtype=np.float64),
            np.array(section.drag.coefficients, dtype=np.float64).reshape(-1, 4),
        )
    elif type(section) is GenericSection:
        scalars[KIND] = SECTION_GENERIC
        scalars[SEC_STALL] = section.stall_angle_rad
        scalars[SEC_BLEND] = section.blend_rate_per_rad
        scalars[GEN_LIFT_SLOPE] = section.lift_slope_per_rad
        scalars[GEN_CD0] = section.zero_lift_drag
        scalars[GEN_CN90] = section.normal_force_at_90
        tables = (empty, empty4, empty, empty4)
    else:
        raise TypeError(f"no native version of the section curves {type(section).__name__}")
    rows = np.array(model.rows, dtype=np.float64).reshape(-1, ROW_WIDTH)
    return PackedStrips(rows, scalars, *tables)


# No fastmath: no fused multiply-adds, no reassociation (numba contracts neither without it).
_njit = numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)


@_njit  # type: ignore[untyped-decorator]
def _round_half_even(x: float) -> float:
    """``float(round(x))``: Python's round (half to even) to an int, then to float (+0.0 for 0)."""
    n = math.floor(x)
    rest = x - n  # exact for |x| < 2^52
    k = int(n)
    if rest > 0.5 or (rest == 0.5 and k % 2 != 0):
        k += 1
    return float(k)


@_njit  # type: ignore[untyped-decorator]
def _logistic(x: float) -> float:
    """:func:`tailsitter.aero.sections._logistic`."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@_njit  # type: ignore[untyped-decorator]
def _beard_sigma(alpha: float, a0: float, m: float) -> float:
    """:func:`tailsitter.aero.sections.beard_sigma` (Beard & McLain 2012, Eq. 4.10)."""
    sigma: float = 1.0 - _logistic(m * (a0 - alpha)) * _logistic(m * (a0 + alpha))
    return sigma


@_njit  # type: ignore[untyped-decorator]
def _cp_offset(abs_alpha: float, stall: float, rate: float) -> float:
    """:func:`tailsitter.aero.sections.cp_offset`, chords behind the quarter chord."""
    if abs_alpha <= 0.5 * math.pi:
        w = _beard_sigma(abs_alpha, stall, rate)
        front: float = w * (0.25 - 0.175 * (1.0 - 2.0 * abs_alpha / math.pi))
        return front
    beta = math.pi - abs_alpha
    back: float = 0.5 - _beard_sigma(beta, stall, rate) * (0.25 - 0.175 * (1.0 - 2.0 * beta / math.pi))
    return back


@_njit  # type: ignore[untyped-decorator]
def _table(knots: NDArray[np.float64], coefficients: NDArray[np.float64], b: float) -> float:
    """One half-circle cubic at ``b`` in [0, pi] (``bisect_right``, the last interval at pi)."""
    lo, hi = 0, knots.shape[0]
    while lo < hi:  # bisect.bisect_right
        mid = (lo + hi) // 2
        if b < knots[mid]:
            hi = mid
        else:
            lo = mid + 1
    i = lo - 1
    last = coefficients.shape[0] - 1
    if i >= last:
        i = last
    t = b - knots[i]
    value: float = coefficients[i, 0] + t * (
        coefficients[i, 1] + t * (coefficients[i, 2] + t * coefficients[i, 3])
    )
    return value


@_njit  # type: ignore[untyped-decorator]
def _coefficients_at(
    scalars: NDArray[np.float64],
    lift_knots: NDArray[np.float64],
    lift_coefficients: NDArray[np.float64],
    drag_knots: NDArray[np.float64],
    drag_coefficients: NDArray[np.float64],
    a: float,
    c: float,
    s: float,
) -> tuple[float, float, float]:
    """The section's ``coefficients_at(alpha, cos, sin)`` -> (CL, CD, Cm), alpha in [-pi, pi]."""
    stall, rate = scalars[SEC_STALL], scalars[SEC_BLEND]
    if scalars[KIND] == SECTION_TABLE:  # SheldahlKlimasSection.lift_drag
        b = -a if a < 0.0 else a
        cl = _table(lift_knots, lift_coefficients, b)
        cd = _table(drag_knots, drag_coefficients, b)
        if a < 0.0:
            cl = -cl
    else:  # GenericSection._parts and _coefficients
        r = a - math.pi * _round_half_even(a / math.pi)
        sigma = 1.0 - _logistic(rate * (stall - r)) * _logistic(rate * (stall + r))
        cn90 = scalars[GEN_CN90]
        cl = (1.0 - sigma) * scalars[GEN_LIFT_SLOPE] * r + sigma * cn90 * s * c
        cd = scalars[GEN_CD0] + sigma * cn90 * s * s
    offset = _cp_offset(-a if a < 0.0 else a, stall, rate)
    return cl, cd, -(cl * c + cd * s) * offset


@_njit  # type: ignore[untyped-decorator]
def strip_loads(
    rows: NDArray[np.float64],
    scalars: NDArray[np.float64],
    lift_knots: NDArray[np.float64],
    lift_coefficients: NDArray[np.float64],
    drag_knots: NDArray[np.float64],
    drag_coefficients: NDArray[np.float64],
    u: float,
    v: float,
    w: float,
    p: float,
    q: float,
    r: float,
    wx: float,
    wy: float,
    wz: float,
    thrust_n: float,
    left: float,
    right: float,
    rudder: float,
    forces: NDArray[np.float64],
) -> tuple[float, float, float, float, float, float]:
    """:func:`tailsitter.aero.segments.segment_wrench` with scalar arguments: (Fx, Fy, Fz, Mx,
    My, Mz), body axes, N and N m about the CM. Velocity and wind in m/s, rates rad/s, thrust N,
    deflections (left elevon, right elevon, rudder) rad. ``forces``: an empty (0, 3) array,
    or one of a row per strip, which then gets each strip's force as ``forces_out`` does."""
    record = forces.shape[0] > 0
    rho, cla, cd0 = scalars[RHO], scalars[LIFT_SLOPE], scalars[CD0]
    flap_stall, flap_rate = scalars[FLAP_STALL], scalars[FLAP_BLEND]
    inflow = u - wx
    # slipstream_increment
    va = inflow if inflow > 0.0 else 0.0
    t = thrust_n if thrust_n > 0.0 else 0.0
    dv = math.sqrt(va * va + 2.0 * t / (rho * scalars[DISC_AREA])) - va
    jet_speed = (inflow if inflow > 0.0 else 0.0) + dv
    torque = scalars[TORQUE_PER_THRUST] * thrust_n
    # swirl_rate
    if torque <= 0.0 or jet_speed <= 0.0:
        swirl = 0.0
    else:
        swirl = scalars[SPIN] * torque / (rho * jet_speed * scalars[SLAB_J])
    two_pi, half_rho = 2.0 * math.pi, 0.5 * rho
    fx = fy = fz = mx = my = mz = 0.0
    for j in range(rows.shape[0]):
        row = rows[j]
        x, y, z, sx, sy, sz, nz, ny = row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7]
        inside, surface, area, chord = row[8] != 0.0, row[9], row[10], row[11]
        eps, cmd, k, h, cf, xf, arm = row[12], row[13], row[14], row[15], row[16], row[17], row[18]
        ax = wx - (u + q * z - r * y)
        ay = wy - (v + r * x - p * z)
        az = wz - (w + p * y - q * x)
        an = ay * ny + az * nz
        free2 = ax * ax + an * an
        if inside:
            ax -= dv
            an += swirl * arm
        v2 = ax * ax + an * an
        if v2 < 1e-12:
            if record:
                forces[j, 0], forces[j, 1], forces[j, 2] = 0.0, 0.0, 0.0
            continue
        speed = math.sqrt(v2)
        ca, sa = -ax / speed, -an / speed
        alpha = math.atan2(-an, -ax)
        cl, cd, cm = _coefficients_at(
            scalars, lift_knots, lift_coefficients, drag_knots, drag_coefficients, alpha, ca, sa
        )
        jet = (v2 - free2) / v2 if inside and v2 > free2 else 0.0
        if jet > 0.0 and k < 1.0:
            cn = cl * ca + (cd - cd0) * sa
            bound = two_pi * k * abs(sa * ca)
            size = cn if cn >= 0.0 else -cn
            if size > bound:
                ratio = bound / size
                ct = (cd - cd0) * ca - cl * sa
                cn *= 1.0 - jet * (1.0 - ratio)
                ct *= 1.0 - jet * (1.0 - ratio * ratio)
                cl = cn * ca - ct * sa
                cd = cd0 + cn * sa + ct * ca
                cm *= 1.0 - jet * (1.0 - ratio)
        flap = 0.0
        if surface >= 0.0:
            index = int(surface)
            delta = left if index == 0 else (right if index == 1 else rudder)
            if delta != 0.0:
                free = 1.0 - jet
                if free > 0.0:
                    rr = alpha - math.pi * _round_half_even(alpha / math.pi)
                    attached = 1.0 - _beard_sigma(rr, flap_stall, flap_rate)
                    de = free * eps * delta
                    dm = free * cmd * delta
                    c2 = ca * ca
                    cl += de * c2 * (attached * cla + 2.0 * (1.0 - attached))
                    cd += 2.0 * (1.0 - attached) * de * sa * ca
                    cm += dm * c2 * (attached + 2.0 * (1.0 - attached) / cla)
                if jet > 0.0:
                    turned = 2.0 * h * abs(ca)
                    least = cla * cf  # min(cla * cf, turned): the first unless the second is less
                    if turned < least:
                        least = turned
                    flap = jet * delta * least / chord
        qs = half_rho * v2 * area
        lift, drag = qs * cl / speed, qs * cd / speed
        f_x = -lift * an + drag * ax
        f_n = lift * ax + drag * an
        f_y, f_z = f_n * ny, f_n * nz
        moment = qs * chord * cm
        fx += f_x
        fy += f_y
        fz += f_z
        mx += y * f_z - z * f_y + moment * sx
        my += z * f_x - x * f_z + moment * sy
        mz += x * f_y - y * f_x + moment * sz
        if flap != 0.0:
            lift = qs * flap / speed
            g_x, g_n = -lift * an, lift * ax
            g_y, g_z = g_n * ny, g_n * nz
            fx += g_x
            fy += g_y
            fz += g_z
            mx += y * g_z - z * g_y
            my += z * g_x - xf * g_z
            mz += xf * g_y - y * g_x
            f_x, f_y, f_z = f_x + g_x, f_y + g_y, f_z + g_z
        if record:
            forces[j, 0], forces[j, 1], forces[j, 2] = f_x, f_y, f_z
    return fx, fy, fz, mx, my, mz


@_njit  # type: ignore[untyped-decorator]
def strip_wrench(
    rows: NDArray[np.float64],
    scalars: NDArray[np.float64],
    lift_knots: NDArray[np.float64],
    lift_coefficients: NDArray[np.float64],
    drag_knots: NDArray[np.float64],
    drag_coefficients: NDArray[np.float64],
    velocity: NDArray[np.float64],
    rates: NDArray[np.float64],
    wind: NDArray[np.float64],
    thrust_n: float,
    deflections: NDArray[np.float64],
    out6: NDArray[np.float64],
) -> None:
    """:func:`strip_loads` on 3-vectors, the wrench (Fx, Fy, Fz, Mx, My, Mz) written to ``out6``."""
    none = np.empty((0, 3))  # no strip forces (a global array would be a read-only constant here)
    loads = strip_loads(
        rows, scalars, lift_knots, lift_coefficients, drag_knots, drag_coefficients,
        velocity[0], velocity[1], velocity[2], rates[0], rates[1], rates[2],
        wind[0], wind[1], wind[2], thrust_n, deflections[0], deflections[1], deflections[2], none,
    )  # fmt: skip
    for i in range(6):
        out6[i] = loads[i]


class NativeStrips:
    """:func:`segment_wrench` for one vehicle's :class:`SegmentModel`, compiled.

    ``NativeStrips(model)(velocity, rates, wind, thrust, deflections)`` returns what
    ``segment_wrench(model, velocity, rates, wind, thrust, deflections)`` does, bit for bit.
    The packing is done once per model object (kept in this instance, keyed on its identity,
    see :meth:`packed`).
    """

    def __init__(self, model: SegmentModel) -> None:
        self.model = model
        self._packs: dict[int, tuple[SegmentModel, PackedStrips]] = {}
        self.arrays = self.packed(model)

    def packed(self, model: SegmentModel) -> PackedStrips:
        """``pack(model)``, computed once per model object (the model is kept alive with it)."""
        entry = self._packs.get(id(model))
        if entry is None or entry[0] is not model:
            entry = (model, pack(model))
            self._packs[id(model)] = entry
        return entry[1]

    def __call__(
        self,
        velocity: Sequence[float],
        rates: Sequence[float],
        wind: Sequence[float],
        thrust_n: float,
        deflections: Sequence[float],
    ) -> Wrench:
        """Body force (N) and moment about the CM (N m), as :func:`segment_wrench`."""
        return _loads(self.arrays, velocity, rates, wind, thrust_n, deflections)

    def with_forces(
        self,
        velocity: Sequence[float],
        rates: Sequence[float],
        wind: Sequence[float],
        thrust_n: float,
        deflections: Sequence[float],
    ) -> tuple[Wrench, list[float]]:
        """The wrench and each strip's force (3 floats a strip, flat), as ``segment_wrench``
        with ``forces_out``."""
        forces = np.empty((self.arrays.rows.shape[0], 3))
        wrench = _loads(self.arrays, velocity, rates, wind, thrust_n, deflections, forces)
        values: list[float] = forces.ravel().tolist()
        return wrench, values


def _loads(
    arrays: PackedStrips,
    velocity: Sequence[float],
    rates: Sequence[float],
    wind: Sequence[float],
    thrust_n: float,
    deflections: Sequence[float],
    forces: NDArray[np.float64] | None = None,
) -> Wrench:
    u, v, w = velocity
    p, q, r = rates
    wx, wy, wz = wind
    left, right, rudder = deflections
    result: Wrench = strip_loads(
        *arrays, float(u), float(v), float(w), float(p), float(q), float(r),
        float(wx), float(wy), float(wz), float(thrust_n), float(left), float(right), float(rudder),
        NO_FORCES if forces is None else forces,
    )  # fmt: skip
    return result


def accelerated(model: SegmentModel) -> SegmentModel:
    """A copy of ``model`` with its compiled evaluation attached (:attr:`SegmentModel.kernel`):
    every :func:`~tailsitter.aero.segments.segment_wrench` of it runs :class:`NativeStrips`
    (:meth:`NativeStrips.with_forces` when strip forces are asked), with the same result bit
    for bit. The kernel is not an init
    field, so ``dataclasses.replace`` of the copy gives a plain model again (never one whose
    kernel was packed from other numbers). Section curves without a native version
    (:func:`pack` refuses them) leave ``model`` as it is."""
    plain = dataclasses.replace(model)
    try:
        kernel = NativeStrips(plain)
    except TypeError:
        return model
    object.__setattr__(plain, "kernel", kernel)
    return plain


def segment_wrench_native(
    model: SegmentModel | PackedStrips | NativeStrips,
    velocity: Sequence[float],
    rates: Sequence[float],
    wind: Sequence[float],
    thrust_n: float,
    deflections: Sequence[float],
) -> Wrench:
    """:func:`segment_wrench` compiled, for a model, its :func:`pack` or a :class:`NativeStrips`.

    A bare :class:`SegmentModel` is packed on every call (about a millisecond): keep a
    :class:`NativeStrips` for repeated calls.
    """
    if isinstance(model, NativeStrips):
        return model(velocity, rates, wind, thrust_n, deflections)
    arrays = model if isinstance(model, PackedStrips) else pack(model)
    return _loads(arrays, velocity, rates, wind, thrust_n, deflections)
