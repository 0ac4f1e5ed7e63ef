"""Section lift, drag and quarter-chord moment over the full circle, -180..180 deg.

The paper's trajectory generator (Sec. IV-A) needs CL and CD "based on the experimental
results of Sheldahl and Klimas"; a transition simulation needs them at every angle of attack:
a tailsitter climbing vertically flies at alpha = 0 and descending vertically, nose up, at
alpha = 180 deg. Two models implement :class:`SectionCurves`:

- :class:`SheldahlKlimasSection`: the NACA 0012 measurements of Sheldahl & Klimas, SAND80-2114
  (1981), ``tailsitter/data/naca0012_sheldahl_klimas_allRe.csv``, at one of its Reynolds numbers
  (default 3.6e5, see :data:`DEFAULT_REYNOLDS`), extended to -180..180 deg by the symmetries of
  a symmetric section, ``CL(-a) = -CL(a)`` and ``CD(-a) = CD(a)``, periodic in 360 deg, and
  interpolated by monotone piecewise-cubic Hermite interpolation (PCHIP, Fritsch & Carlson
  1980, with the Fritsch & Butland harmonic-mean slopes): it passes through every retained
  data point, is C1 everywhere (no kink for a controller to chatter on) and monotone between
  knots (no overshoot, no extremum the data do not have).
- :class:`GenericSection`: the paper's generic form (Fig. 6): linear lift to stall, a flat
  plate beyond, blended by the sigmoid sigma(alpha) of Beard & McLain, "Small Unmanned
  Aircraft" (2012), Eq. 4.10.

Angles in rad, positive nose up relative to the oncoming flow; coefficients dimensionless;
the moment is about the quarter chord, positive nose up (Cm > 0 raises the leading edge).

Quarter-chord moment (the Sheldahl & Klimas tables have none). A symmetric section in attached
flow has no moment about its quarter chord (thin-airfoil theory, e.g. Anderson, "Fundamentals
of Aerodynamics", Sec. 4.7). Separated, the section acts like a flat plate whose normal force
``CN = CL cos a + CD sin a`` acts behind the quarter chord by
``0.25 - 0.175 (1 - 2|a|/pi)`` chords (Khan & Nahon, "Real-time modeling of agile fixed-wing
UAV aerodynamics", ICUAS 2015, after Lindenburg's ECN-C--03-025): 0.075 c just past stall, the
mid-chord at 90 deg. Beyond 90 deg the flow meets the trailing edge first, so the picture is
mirrored about mid-chord: reversed attached flow near 180 deg has its centre of pressure at the
three-quarter chord (the quarter chord seen from the trailing edge). The two regimes are
blended by a separation weight, Beard's sigma measured from 0 and from 180 deg (each class
states its stall angle), so ``Cm = -CN * offset(alpha)`` is C1 and odd in alpha, vanishes at
0 and 180 deg with CN, and is -CN/4 at 90 deg (the normal force on the mid-chord).

Scalar methods run ~20-40 times per physics step inside the MuJoCo callback, so they are
plain-float Python (``bisect`` into precomputed tuples, the ``math`` module); the ``*_array``
methods are the numpy equivalents for plots and tests.
"""

from __future__ import annotations

import bisect
import dataclasses
import itertools
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailsitter import resources
from tailsitter.errors import InputError

TAU = 2.0 * math.pi
DEG = math.pi / 180.0

DATA_FILE = "naca0012_sheldahl_klimas_allRe.csv"

DEFAULT_REYNOLDS = 3.6e5
"""The Reynolds number of the default NACA 0012 curves.

The Pogo's wing meets Re ~1.5e5-3e5 (chord 0.2-0.35 m in a 12-14 m/s slipstream; 2.5e5 at
the mean chord in the 10 m/s cruise of the Fig. 7 path); the table's 1.6e5 and 3.6e5 columns
bracket it. 3.6e5 is taken: below 6 deg, where cruise and the vertical segments fly, both
columns have the same CL (0.11 per deg) and the 3.6e5 drag is 0.002-0.003 lower (25% at 0 deg,
the usual Re trend); from 30 deg on the table is the same for every Reynolds number; in
between, the 1.6e5 stall hinges on a suspect cell (10 deg, see :data:`SUSPECT_CELLS`) while the
3.6e5 stall is fully populated. The choice matters past stall: the 1.6e5 lift falls to 0.11
after its stall (0.28 at 3.6e5), so a stalled level trim exists up to ~14 m/s instead of
9.1 m/s (see :data:`tailsitter.paths.FIGURE7_CRUISE_SPEED_M_S`).
``SheldahlKlimasSection.from_data(reynolds=1.6e5)`` gives the other bracket.
"""

SUSPECT_CELLS: tuple[tuple[str, float, float, str], ...] = (
    # (coefficient, Reynolds number, alpha in deg, why). Below 30 deg a cell cannot be
    # cross-checked against the other columns, so a suspect one is dropped and the
    # interpolant bridges it from its neighbours.
    ("CL", 3.6e5, 23.0, "0.7115 lies below both neighbours 0.7179 and 0.8246 (0.7715 fits)"),
    ("CL", 1.6e5, 10.0, "a stalled lift 0.1325 beside an attached-flow drag 0.0188"),
)

CONSENSUS_FROM_DEG = 30.0
"""From this angle on, the report's rows do not depend on Re; a cell that differs from the
value shared by most of the eleven columns is a transcription slip and is replaced by it."""


@runtime_checkable
class SectionCurves(Protocol):
    """A symmetric section's coefficients at any angle of attack (rad, wrapped to +-pi)."""

    @property
    def name(self) -> str: ...

    def cl(self, alpha_rad: float) -> float:
        """Lift coefficient, perpendicular to the flow."""
        ...

    def cd(self, alpha_rad: float) -> float:
        """Drag coefficient, along the flow."""
        ...

    def cm(self, alpha_rad: float) -> float:
        """Quarter-chord pitching moment coefficient, positive nose up."""
        ...

    def lift_drag(self, alpha_rad: float) -> tuple[float, float]:
        """(CL, CD) in one call: one angle wrap for both, for inner loops."""
        ...

    def coefficients(self, alpha_rad: float) -> tuple[float, float, float]:
        """(CL, CD, Cm) in one call: one angle wrap for the three, for the callback."""
        ...

    def coefficients_at(
        self, alpha_rad: float, cos_alpha: float, sin_alpha: float
    ) -> tuple[float, float, float]:
        """:meth:`coefficients` with alpha's cosine and sine given (the strip loop has them)."""
        ...

    def cl_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]: ...

    def cd_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]: ...

    def cm_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]: ...


# --- centre-of-pressure model for the quarter-chord moment -------------------------------


def separated_cp_offset(beta_rad: float) -> float:
    """Khan & Nahon (2015) separated-flow centre of pressure behind the quarter chord, chords.

    ``0.25 - 0.175 (1 - 2 beta / pi)`` for ``0 <= beta <= pi/2``: 0.075 at 0, 0.25 at pi/2.
    """
    return 0.25 - 0.175 * (1.0 - 2.0 * beta_rad / math.pi)


def cp_offset(abs_alpha_rad: float, stall_angle_rad: float, rate_per_rad: float) -> float:
    """Centre of pressure behind the quarter chord, chords, for ``0 <= |alpha| <= pi``.

    The separation weight is Beard's sigma of the angle from 0 (or, beyond 90 deg, from pi):
    attached flow puts the centre of pressure on the quarter chord (offset 0) or, tail first,
    on the three-quarter chord (offset 0.5); separated flow on Khan & Nahon's line, mirrored
    about mid-chord beyond 90 deg. Continuous with a continuous slope at 90 deg (sigma = 1
    there to 1e-30).
    """
    if abs_alpha_rad <= 0.5 * math.pi:
        w = beard_sigma(abs_alpha_rad, stall_angle_rad, rate_per_rad)
        return w * separated_cp_offset(abs_alpha_rad)
    beta = math.pi - abs_alpha_rad
    return 0.5 - beard_sigma(beta, stall_angle_rad, rate_per_rad) * separated_cp_offset(beta)


def _cp_offset_array(
    abs_alpha: NDArray[np.float64], stall_angle_rad: float, rate_per_rad: float
) -> NDArray[np.float64]:
    w0 = _beard_sigma_array(abs_alpha, stall_angle_rad, rate_per_rad)
    wpi = _beard_sigma_array(math.pi - abs_alpha, stall_angle_rad, rate_per_rad)
    front = w0 * (0.25 - 0.175 * (1.0 - 2.0 * abs_alpha / math.pi))
    back = 0.5 - wpi * (0.25 - 0.175 * (1.0 - 2.0 * (math.pi - abs_alpha) / math.pi))
    out: NDArray[np.float64] = np.where(abs_alpha <= 0.5 * math.pi, front, back)
    return out


def _logistic(x: float) -> float:
    """1 / (1 + e^-x) without overflow."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


def _logistic_array(x: NDArray[np.float64]) -> NDArray[np.float64]:
    e = np.exp(-np.abs(x))
    out: NDArray[np.float64] = np.where(x >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))
    return out


def beard_sigma(alpha_rad: float, stall_angle_rad: float, rate_per_rad: float) -> float:
    """The blending function of Beard & McLain (2012), Eq. 4.10, dimensionless.

    ``sigma = (1 + e^{-M(a - a0)} + e^{M(a + a0)}) / ((1 + e^{-M(a - a0)})(1 + e^{M(a + a0)}))``,
    0 well inside ``|a| < a0`` and 1 well outside. Evaluated in the equivalent overflow-free form
    ``1 - sigma = logistic(M (a0 - a)) * logistic(M (a0 + a))``.
    """
    m, a0 = rate_per_rad, stall_angle_rad
    return 1.0 - _logistic(m * (a0 - alpha_rad)) * _logistic(m * (a0 + alpha_rad))


def _beard_sigma_array(
    alpha_rad: NDArray[np.float64], stall_angle_rad: float, rate_per_rad: float
) -> NDArray[np.float64]:
    m, a0 = rate_per_rad, stall_angle_rad
    return 1.0 - _logistic_array(m * (a0 - alpha_rad)) * _logistic_array(m * (a0 + alpha_rad))


def _wrap_array(alpha_rad: ArrayLike) -> NDArray[np.float64]:
    """Angles wrapped to [-pi, pi]; values already inside are returned unchanged."""
    a = np.asarray(alpha_rad, dtype=float)
    inside = np.abs(a) <= math.pi
    out: NDArray[np.float64] = np.where(inside, a, np.remainder(a + math.pi, TAU) - math.pi)
    return out


# --- monotone cubic Hermite interpolation ------------------------------------------------


def pchip_slopes(x: Sequence[float], y: Sequence[float]) -> list[float]:
    """Fritsch-Butland slopes at the interior knots of (x, y) (the first and last are unused).

    At a knot where the secants change sign (a local extremum of the data) or one is zero,
    the slope is 0; otherwise it is their weighted harmonic mean
    ``(w1 + w2) / (w1 / s0 + w2 / s1)``, ``w1 = 2 h1 + h0``, ``w2 = h1 + 2 h0``, which keeps
    ``|slope| <= 3 min(|s0|, |s1|)``: the Fritsch-Carlson condition for a monotone cubic.
    """
    n = len(x)
    h = [x[k + 1] - x[k] for k in range(n - 1)]
    s = [(y[k + 1] - y[k]) / h[k] for k in range(n - 1)]
    d = [0.0] * n
    for k in range(1, n - 1):
        s0, s1 = s[k - 1], s[k]
        if s0 * s1 <= 0.0:
            continue
        w1 = 2.0 * h[k] + h[k - 1]
        w2 = h[k] + 2.0 * h[k - 1]
        d[k] = (w1 + w2) / (w1 / s0 + w2 / s1)
    return d


@dataclasses.dataclass(frozen=True)
class HalfCircleTable:
    """A C1 piecewise cubic on knots ``0 = x_0 < ... < x_n = pi`` (rad), extended by symmetry.

    ``odd``: f(-a) = -f(a) (lift), else f(-a) = f(a) (drag); both are 2 pi periodic. The
    slopes at 0 and pi come from the mirrored and wrapped neighbours, so the extension is C1
    across 0 and +-pi. Interval k holds ``c0 + c1 t + c2 t^2 + c3 t^3``, ``t = a - x_k``.
    """

    knots_rad: tuple[float, ...]
    values: tuple[float, ...]
    odd: bool
    coefficients: tuple[tuple[float, float, float, float], ...]

    @property
    def last_interval(self) -> int:
        return len(self.coefficients) - 1

    @classmethod
    def build(cls, knots_rad: Sequence[float], values: Sequence[float], odd: bool) -> HalfCircleTable:
        x = [float(v) for v in knots_rad]
        y = [float(v) for v in values]
        if len(x) < 3 or x[0] != 0.0 or abs(x[-1] - math.pi) > 1e-12:
            raise ValueError("knots must run from 0 to pi")
        if any(b <= a for a, b in itertools.pairwise(x)):
            raise ValueError("knots must increase")
        x[-1] = math.pi
        if odd and (y[0] != 0.0 or y[-1] != 0.0):
            raise ValueError("an odd, 2 pi periodic function vanishes at 0 and pi")
        sign = -1.0 if odd else 1.0
        # One neighbour on each side: the mirror image of x_1 below 0, and beyond pi the
        # image of x_{n-1}: f(2 pi - x) = f(-x) = sign * f(x).
        ext_x = [-x[1], *x, TAU - x[-2]]
        ext_y = [sign * y[1], *y, sign * y[-2]]
        d = pchip_slopes(ext_x, ext_y)[1:-1]
        coefficients = []
        for k in range(len(x) - 1):
            h = x[k + 1] - x[k]
            secant = (y[k + 1] - y[k]) / h
            c2 = (3.0 * secant - 2.0 * d[k] - d[k + 1]) / h
            c3 = (d[k] + d[k + 1] - 2.0 * secant) / (h * h)
            coefficients.append((y[k], d[k], c2, c3))
        return cls(tuple(x), tuple(y), odd, tuple(coefficients))

    def __call__(self, alpha_rad: float) -> float:
        a = alpha_rad
        if a > math.pi or a < -math.pi:
            a = math.remainder(a, TAU)
        sign = 1.0
        if a < 0.0:
            a = -a
            if self.odd:
                sign = -1.0
        knots = self.knots_rad
        i = bisect.bisect_right(knots, a) - 1
        if i >= len(self.coefficients):
            i -= 1  # a == pi, the last knot
        c0, c1, c2, c3 = self.coefficients[i]
        t = a - knots[i]
        return sign * (c0 + t * (c1 + t * (c2 + t * c3)))

    def evaluate_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        a = _wrap_array(alpha_rad)
        sign = np.where(a < 0.0, -1.0, 1.0) if self.odd else np.ones_like(a)
        folded = np.abs(a)
        knots = np.asarray(self.knots_rad)
        c = np.asarray(self.coefficients)
        i = np.clip(np.searchsorted(knots, folded, side="right") - 1, 0, len(c) - 1)
        t = folded - knots[i]
        out: NDArray[np.float64] = sign * (c[i, 0] + t * (c[i, 1] + t * (c[i, 2] + t * c[i, 3])))
        return out


# --- the Sheldahl & Klimas NACA 0012 section -----------------------------------------------


@dataclasses.dataclass(frozen=True)
class SectionData:
    """One Reynolds number's column of the table, 0..180 deg, after the suspect-cell policy.

    ``cl_points`` and ``cd_points`` are the retained ``(alpha_deg, value)`` pairs the
    interpolant passes through; ``dropped`` are the cells left out, ``corrected`` the
    ``(coefficient, alpha_deg, as_found, used)`` cells replaced by their row's consensus.
    """

    reynolds: float
    cl_points: tuple[tuple[float, float], ...]
    cd_points: tuple[tuple[float, float], ...]
    dropped: tuple[tuple[str, float, float, str], ...]
    corrected: tuple[tuple[str, float, float, float], ...]


def _reynolds_of(column: str) -> float:
    return float(column.split("_Re", 1)[1])


def read_table(path: Path) -> tuple[list[float], dict[str, list[float]]]:
    """Parse the CSV (``#`` lines are comments): (alpha in deg, {column name: values})."""
    lines = [
        line.strip()
        for line in path.read_text(encoding="utf-8").splitlines()
        if line.strip() and not line.lstrip().startswith("#")
    ]
    header = lines[0].split(",")
    rows = [[float(v) for v in line.split(",")] for line in lines[1:]]
    if header[0] != "alpha_deg" or any(len(r) != len(header) for r in rows):
        raise InputError(str(path), None, "expected alpha_deg and equally long rows")
    columns = {name: [r[j] for r in rows] for j, name in enumerate(header) if j > 0}
    return [r[0] for r in rows], columns


def available_reynolds(path: Path | None = None) -> tuple[float, ...]:
    """The Reynolds numbers the table holds."""
    _, columns = read_table(path or resources.data_path(DATA_FILE))
    return tuple(sorted({_reynolds_of(c) for c in columns}))


def section_data(reynolds: float = DEFAULT_REYNOLDS, path: Path | None = None) -> SectionData:
    """One column of the table with the suspect-cell policy applied (see the module notes)."""
    source = path or resources.data_path(DATA_FILE)
    alpha_deg, columns = read_table(source)
    known = sorted({_reynolds_of(c) for c in columns})
    match = [r for r in known if math.isclose(r, reynolds, rel_tol=1e-9)]
    if not match:
        listed = ", ".join(f"{r:g}" for r in known)
        raise InputError(str(source), "reynolds", f"no column at {reynolds:g}; expected one of: {listed}")
    re_key = match[0]
    dropped = []
    corrected = []
    points: dict[str, list[tuple[float, float]]] = {}
    for coefficient in ("CL", "CD"):
        mine = columns[
            next(c for c in columns if c.startswith(coefficient + "_") and _reynolds_of(c) == re_key)
        ]
        others = [v for c, v in columns.items() if c.startswith(coefficient + "_")]
        kept = []
        for j, a in enumerate(alpha_deg):
            value = mine[j]
            why = next(
                (w for c, r, aa, w in SUSPECT_CELLS if c == coefficient and r == re_key and aa == a),
                None,
            )
            if why is not None:
                dropped.append((coefficient, a, value, why))
                continue
            if a >= CONSENSUS_FROM_DEG:
                consensus, count = Counter(col[j] for col in others).most_common(1)[0]
                if value != consensus and count > len(others) // 2:
                    corrected.append((coefficient, a, value, consensus))
                    value = consensus
            kept.append((a, value))
        points[coefficient] = kept
    return SectionData(re_key, tuple(points["CL"]), tuple(points["CD"]), tuple(dropped), tuple(corrected))


@dataclasses.dataclass(frozen=True)
class SheldahlKlimasSection:
    """NACA 0012 through 360 deg from Sheldahl & Klimas (1981), PCHIP-interpolated.

    Passes through every retained data point (``data``); C1; monotone between knots;
    ``CL`` odd, ``CD`` even, both 2 pi periodic. The quarter-chord moment uses the module's
    centre-of-pressure model with a separation weight that is Beard's sigma (Eq. 4.10) at
    ``stall_angle_rad`` = 12 deg (the middle of the table's 3.6e5 stall, where CL falls from
    0.98 at 10 deg to 0.28 at 13 deg) and ``blend_rate_per_rad`` = 50 (Beard's value), measured
    from 0 and, for the reversed flow, from 180 deg; the same for every Reynolds number (the
    moment model is coarser than that difference).
    """

    data: SectionData
    lift: HalfCircleTable
    drag: HalfCircleTable
    stall_angle_rad: float = 12.0 * DEG
    blend_rate_per_rad: float = 50.0

    @classmethod
    def from_data(cls, reynolds: float = DEFAULT_REYNOLDS, path: Path | None = None) -> SheldahlKlimasSection:
        data = section_data(reynolds, path)

        def table(points: tuple[tuple[float, float], ...], odd: bool) -> HalfCircleTable:
            return HalfCircleTable.build([a * DEG for a, _ in points], [v for _, v in points], odd)

        return cls(data, table(data.cl_points, odd=True), table(data.cd_points, odd=False))

    @property
    def name(self) -> str:
        return f"naca0012 (Sheldahl & Klimas, Re {self.data.reynolds:.3g})"

    def cl(self, alpha_rad: float) -> float:
        return self.lift(alpha_rad)

    def cd(self, alpha_rad: float) -> float:
        return self.drag(alpha_rad)

    def cm(self, alpha_rad: float) -> float:
        return self.coefficients(alpha_rad)[2]

    def lift_drag(self, alpha_rad: float) -> tuple[float, float]:
        # Both tables inlined (this is the integrators' and the callback's inner loop).
        a = alpha_rad
        if a > math.pi or a < -math.pi:
            a = math.remainder(a, TAU)
        b = -a if a < 0.0 else a
        lift, drag = self.lift, self.drag
        knots = lift.knots_rad
        i = bisect.bisect_right(knots, b) - 1
        if i >= lift.last_interval:
            i = lift.last_interval
        c0, c1, c2, c3 = lift.coefficients[i]
        t = b - knots[i]
        cl = c0 + t * (c1 + t * (c2 + t * c3))
        knots = drag.knots_rad
        i = bisect.bisect_right(knots, b) - 1
        if i >= drag.last_interval:
            i = drag.last_interval
        c0, c1, c2, c3 = drag.coefficients[i]
        t = b - knots[i]
        cd = c0 + t * (c1 + t * (c2 + t * c3))
        return (-cl if a < 0.0 else cl), cd

    def coefficients(self, alpha_rad: float) -> tuple[float, float, float]:
        a = alpha_rad
        if a > math.pi or a < -math.pi:
            a = math.remainder(a, TAU)
        return self.coefficients_at(a, math.cos(a), math.sin(a))

    def coefficients_at(
        self, alpha_rad: float, cos_alpha: float, sin_alpha: float
    ) -> tuple[float, float, float]:
        a = alpha_rad
        if a > math.pi or a < -math.pi:
            a = math.remainder(a, TAU)
        cl, cd = self.lift_drag(a)
        offset = cp_offset(-a if a < 0.0 else a, self.stall_angle_rad, self.blend_rate_per_rad)
        return cl, cd, -(cl * cos_alpha + cd * sin_alpha) * offset

    def cl_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        return self.lift.evaluate_array(alpha_rad)

    def cd_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        return self.drag.evaluate_array(alpha_rad)

    def cm_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        a = _wrap_array(alpha_rad)
        normal = self.cl_array(a) * np.cos(a) + self.cd_array(a) * np.sin(a)
        offset = _cp_offset_array(np.abs(a), self.stall_angle_rad, self.blend_rate_per_rad)
        out: NDArray[np.float64] = -normal * offset
        return out


# --- the paper's generic form ----------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class GenericSection:
    """The paper's generic curves (Fig. 6): linear to stall, a flat plate beyond.

    With ``r`` the angle from the nearer of 0 and +-pi (``r = a - pi round(a / pi)``, in
    [-pi/2, pi/2]: the flow meets the leading edge near 0 and the trailing edge near 180 deg,
    and a symmetric section lifts alike both ways) and Beard & McLain's sigma (Eq. 4.10):

    - ``CL = (1 - sigma(r)) CLa r + sigma(r) (CN90 / 2) sin 2a`` (Eq. 4.9's blend; the flat
      plate is the normal-force plate ``CN = CN90 sin a``, ``CL = CN cos a``, which the
      NACA 0012 data follow past stall: CL(45 deg) = 1.085; Beard's own Newtonian plate
      ``2 sign(a) sin^2 a cos a`` gives only 0.71 there);
    - ``CD = CD0 + sigma(r) CN90 sin^2 a`` (``CD = CN sin a`` past stall, the profile drag CD0
      in attached flow);
    - ``Cm = -CN * offset``, the module's centre-of-pressure model with weight sigma.

    Defaults: CLa = 2 pi (thin airfoil, the paper's Eq. 8), stall at 11.5 deg (the middle of
    the NACA 0012 drop at Re 3.6e5, 11-12 deg), M = 50 per rad (Beard's Aerosonde value:
    sigma goes from 0.1 to 0.9 over 2 ln 9 / M = 5 deg), CD0 = 0.0079 (the NACA 0012 minimum
    at Re 3.6e5), CN90 = 2 (a flat plate broadside, Hoerner's 1.98 for a 2-D plate, rounded;
    the NACA 0012 reaches 1.8). All 2 pi periodic, CL odd, CD even.
    """

    lift_slope_per_rad: float = TAU
    stall_angle_rad: float = 11.5 * DEG
    blend_rate_per_rad: float = 50.0
    zero_lift_drag: float = 0.0079
    normal_force_at_90: float = 2.0

    def __post_init__(self) -> None:
        checks = (
            ("lift_slope_per_rad", 0.0 < self.lift_slope_per_rad <= 10.0),
            ("stall_angle_rad", 0.0 < self.stall_angle_rad < 0.5 * math.pi),
            ("blend_rate_per_rad", 1.0 <= self.blend_rate_per_rad <= 1000.0),
            ("zero_lift_drag", 0.0 <= self.zero_lift_drag < 1.0),
            ("normal_force_at_90", 0.0 < self.normal_force_at_90 <= 3.0),
        )
        for key, ok in checks:
            if not ok:
                raise ValueError(f"GenericSection.{key} = {getattr(self, key)!r} is out of range")

    @property
    def name(self) -> str:
        return "generic (linear + flat plate, Beard & McLain blend)"

    def _parts(self, a: float) -> tuple[float, float, float]:
        """(r, sigma(r), a) for a wrapped to [-pi, pi]."""
        if a > math.pi or a < -math.pi:
            a = math.remainder(a, TAU)
        r = a - math.pi * round(a / math.pi)
        m, a0 = self.blend_rate_per_rad, self.stall_angle_rad
        sigma = 1.0 - _logistic(m * (a0 - r)) * _logistic(m * (a0 + r))
        return r, sigma, a

    def cl(self, alpha_rad: float) -> float:
        r, sigma, a = self._parts(alpha_rad)
        plate = self.normal_force_at_90 * math.sin(a) * math.cos(a)
        return (1.0 - sigma) * self.lift_slope_per_rad * r + sigma * plate

    def cd(self, alpha_rad: float) -> float:
        _, sigma, a = self._parts(alpha_rad)
        s = math.sin(a)
        return self.zero_lift_drag + sigma * self.normal_force_at_90 * s * s

    def cm(self, alpha_rad: float) -> float:
        return self.coefficients(alpha_rad)[2]

    def lift_drag(self, alpha_rad: float) -> tuple[float, float]:
        r, sigma, a = self._parts(alpha_rad)
        s, c = math.sin(a), math.cos(a)
        cn90 = self.normal_force_at_90
        return (
            (1.0 - sigma) * self.lift_slope_per_rad * r + sigma * cn90 * s * c,
            self.zero_lift_drag + sigma * cn90 * s * s,
        )

    def coefficients(self, alpha_rad: float) -> tuple[float, float, float]:
        r, sigma, a = self._parts(alpha_rad)
        return self._coefficients(r, sigma, a, math.cos(a), math.sin(a))

    def coefficients_at(
        self, alpha_rad: float, cos_alpha: float, sin_alpha: float
    ) -> tuple[float, float, float]:
        r, sigma, a = self._parts(alpha_rad)
        return self._coefficients(r, sigma, a, cos_alpha, sin_alpha)

    def _coefficients(
        self, r: float, sigma: float, a: float, c: float, s: float
    ) -> tuple[float, float, float]:
        cn90 = self.normal_force_at_90
        cl = (1.0 - sigma) * self.lift_slope_per_rad * r + sigma * cn90 * s * c
        cd = self.zero_lift_drag + sigma * cn90 * s * s
        offset = cp_offset(-a if a < 0.0 else a, self.stall_angle_rad, self.blend_rate_per_rad)
        return cl, cd, -(cl * c + cd * s) * offset

    def _parts_array(
        self, alpha_rad: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        a = _wrap_array(alpha_rad)
        r = a - math.pi * np.round(a / math.pi)
        return r, _beard_sigma_array(r, self.stall_angle_rad, self.blend_rate_per_rad), a

    def cl_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        r, sigma, a = self._parts_array(alpha_rad)
        plate = self.normal_force_at_90 * np.sin(a) * np.cos(a)
        out: NDArray[np.float64] = (1.0 - sigma) * self.lift_slope_per_rad * r + sigma * plate
        return out

    def cd_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        _, sigma, a = self._parts_array(alpha_rad)
        out: NDArray[np.float64] = self.zero_lift_drag + sigma * self.normal_force_at_90 * np.sin(a) ** 2
        return out

    def cm_array(self, alpha_rad: ArrayLike) -> NDArray[np.float64]:
        a = _wrap_array(alpha_rad)
        normal = self.cl_array(a) * np.cos(a) + self.cd_array(a) * np.sin(a)
        offset = _cp_offset_array(np.abs(a), self.stall_angle_rad, self.blend_rate_per_rad)
        out: NDArray[np.float64] = -normal * offset
        return out


# --- chosen by name ---------------------------------------------------------------------------

SECTION_NAMES: tuple[str, ...] = ("generic", "naca0012")


def section_curves(name: str, *, reynolds: float = DEFAULT_REYNOLDS) -> SectionCurves:
    """The section model called ``name``: ``"naca0012"`` (Sheldahl & Klimas at ``reynolds``)
    or ``"generic"`` (the paper's generic form with its defaults).

    Raises :class:`~tailsitter.errors.InputError` on an unknown name.
    """
    if name == "naca0012":
        return SheldahlKlimasSection.from_data(reynolds)
    if name == "generic":
        return GenericSection()
    raise InputError(
        "section", None, f"unknown section curves {name!r}; expected one of: {', '.join(SECTION_NAMES)}"
    )
