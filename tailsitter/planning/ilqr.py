"""Box-constrained iterative LQR (DDP with a Gauss-Newton cost), compiled with numba.

The problem: states ``x_0 .. x_N`` (``x_0`` given), controls ``u_0 .. u_{N-1}``, a knot map
``x_{k+1} = f(x_k, u_k)`` (any numba-compiled ``knot(x, u, dynamics, out)``), and the cost

    J = sum_k sum_i R_ki u_ki^2 + sum_{k>=1} [ sum_i W_ki (x_ki - r_ki)^2 + soft(x_k) + stall(x_k) ]

``soft``: quadratic hinges ``w (x_i - hi)^2`` above and ``w (x_i - lo)^2`` below a band of
chosen states; ``stall``: ``w s(V) (alpha - alpha_max)^2`` where the angle of attack
``alpha = theta - atan2(z', x')`` is above ``alpha_max``, ``s`` a smoothstep of the speed
between two bounds (the wing's stall matters only where its dynamic pressure does). Hinges
enter the backward pass as Gauss-Newton terms (their residual's Jacobian squared).

Controls are the *steps* of commands carried in the state (``cmd_index``): the box of control
``i`` at a state is ``max(-step_i, lo_i - x[cmd_i]) <= u_i <= min(step_i, hi_i - x[cmd_i])``,
so the commands stay in ``[lo, hi]`` and move at most ``step`` a knot; every rollout clamps to
it, so no returned trajectory breaks a bound. The algorithm is Tassa, Mansard & Todorov,
"Control-limited differential dynamic programming", ICRA 2014: the backward pass solves each
knot's box QP exactly (for up to three controls, by trying every face of the box) and keeps
feedback only in the free controls; the forward pass rolls the nonlinear map out with that
feedback and a line search on the feed-forward; a Levenberg-Marquardt term ``mu`` on ``Quu``
grows on a failed step. Derivatives of the knot map are forward differences (one knot per
state and control; around a rollout the unperturbed knot is the next state, not evaluated
again), computed for all knots in parallel, every knot writing only its own rows, so the
result does not depend on the threads' timing.

Two shortcuts that leave every bit of the result as it was: a rejected step keeps the
trajectory, so its linearisation is reused (the next pass changes only ``mu``); and a line
search's rollout is abandoned once the cost of its knots so far passes the bar the step must
get under (the cost is a sum of terms that are never negative, so the verdict is already
known). Together they take a third off a plan (``benchmarks/bench_planning.py``).

A start from a trajectory that the controls do not produce (``feasible=False``) takes the
first forward pass with no feed-forward: the states are then the nonlinear rollout of the
given controls under the backward pass's feedback toward the given states.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

_njit = numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)
LINE_SEARCH = (1.0, 0.5, 0.25, 0.1, 0.05, 0.02, 0.01)
FD_STEP = 1e-7  # relative forward-difference step of the knot map's derivatives
MU_MIN, MU_MAX = 1e-9, 1e10
ARMIJO = 1e-4  # a step must reduce the cost by this fraction of the reduction it predicted
ABANDON_MARGIN = 1e-9  # relative: a rollout is abandoned once its partial cost is this far past the bar

# Small dense linear algebra written out: every sum in one fixed order, so that a plan is the
# same bits on every CPU (numba's ``@`` and ``np.linalg`` call the BLAS and LAPACK, whose
# order of summation differs between machines; iLQR's line searches would amplify a last bit
# into another local optimum).


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)  # type: ignore[untyped-decorator]
def mat_mul(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a @ b``."""
    n, m = a.shape
    p = b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for j in range(p):
            total = 0.0
            for k in range(m):
                total += a[i, k] * b[k, j]
            out[i, j] = total
    return out


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)  # type: ignore[untyped-decorator]
def tmat_mul(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a.T @ b``."""
    m, n = a.shape
    p = b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for j in range(p):
            total = 0.0
            for k in range(m):
                total += a[k, i] * b[k, j]
            out[i, j] = total
    return out


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)  # type: ignore[untyped-decorator]
def mat_vec(a: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a @ x``."""
    n, m = a.shape
    out = np.zeros(n)
    for i in range(n):
        total = 0.0
        for k in range(m):
            total += a[i, k] * x[k]
        out[i] = total
    return out


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)  # type: ignore[untyped-decorator]
def tmat_vec(a: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a.T @ x``."""
    m, n = a.shape
    out = np.zeros(n)
    for i in range(n):
        total = 0.0
        for k in range(m):
            total += a[k, i] * x[k]
        out[i] = total
    return out


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)  # type: ignore[untyped-decorator]
def lin_solve(h: NDArray[np.float64], rhs: NDArray[np.float64]) -> NDArray[np.float64]:
    """``h^-1 rhs`` (rhs: (n, p)) by Gaussian elimination with partial pivoting."""
    n = h.shape[0]
    a = h.copy()
    x = rhs.copy()
    for c in range(n):
        pivot = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[pivot, c]):
                pivot = r
        if pivot != c:
            for j in range(n):
                a[c, j], a[pivot, j] = a[pivot, j], a[c, j]
            for j in range(x.shape[1]):
                x[c, j], x[pivot, j] = x[pivot, j], x[c, j]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            for j in range(c, n):
                a[r, j] -= f * a[c, j]
            for j in range(x.shape[1]):
                x[r, j] -= f * x[c, j]
    for c in range(n - 1, -1, -1):
        for j in range(x.shape[1]):
            total = x[c, j]
            for k in range(c + 1, n):
                total -= a[c, k] * x[k, j]
            x[c, j] = total / a[c, c]
    return x


@dataclasses.dataclass(frozen=True)
class Bounds:
    """The commands carried in the state and their limits: state index, range, step per knot."""

    command_index: tuple[int, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    step: tuple[float, ...]

    def arrays(
        self,
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return (
            np.array(self.command_index, dtype=np.int64),
            np.array(self.low, dtype=np.float64),
            np.array(self.high, dtype=np.float64),
            np.array(self.step, dtype=np.float64),
        )


@dataclasses.dataclass(frozen=True)
class Cost:
    """The cost's arrays: ``reference`` and ``weights`` (N+1, n), ``control_weights`` (N, m),
    ``soft`` rows ``(state index, low, high, weight)``, ``stall`` ``(pitch index, x' index,
    z' index, alpha_max rad, speed from m/s, speed to m/s, weight)`` (weight 0: none).
    ``clock`` and ``path_table``: free timing (empty ``clock``: none), see :func:`stage_terms`."""

    reference: NDArray[np.float64]
    weights: NDArray[np.float64]
    control_weights: NDArray[np.float64]
    soft: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((0, 4)))
    stall: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros(7))
    clock: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    path_table: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 1)))

    def arrays(self) -> tuple[NDArray[Any], ...]:
        """The arrays in the order the compiled passes take them."""
        return (
            self.reference,
            self.weights,
            self.control_weights,
            self.soft,
            self.stall,
            self.clock,
            self.path_table,
        )


@dataclasses.dataclass(frozen=True)
class Solution:
    """The optimised trajectory, its feedback gains (N, m, n), the cost's history per accepted
    iteration, and why the solver stopped."""

    states: NDArray[np.float64]
    controls: NDArray[np.float64]
    gains: NDArray[np.float64]
    cost: float
    history: tuple[float, ...]
    stopped: str


@_njit  # type: ignore[untyped-decorator]
def box_qp(
    h: NDArray[np.float64], g: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``min 1/2 d'Hd + g'd`` over ``lo <= d <= hi`` (H positive definite, up to three
    variables): the best of the unconstrained minimisers on every face of the box that lie in
    it (the optimum of a convex QP is one of them). Returns d and which variables are free."""
    n = g.shape[0]
    best = math.inf
    best_d = np.zeros(n)
    best_free = np.zeros(n, dtype=np.bool_)
    for code in range(3**n):
        d = np.zeros(n)
        free = np.zeros(n, dtype=np.bool_)
        c = code
        for i in range(n):
            face = c % 3
            c //= 3
            if face == 0:
                free[i] = True
            elif face == 1:
                d[i] = lo[i]
            else:
                d[i] = hi[i]
        idx = np.where(free)[0]
        m = idx.shape[0]
        if m > 0:
            hf = np.empty((m, m))
            rhs = np.empty(m)
            for a in range(m):
                rhs[a] = -g[idx[a]]
                for j in range(n):
                    if not free[j]:
                        rhs[a] -= h[idx[a], j] * d[j]
                for b in range(m):
                    hf[a, b] = h[idx[a], idx[b]]
            sol = lin_solve(hf, rhs.reshape(m, 1))
            for a in range(m):
                d[idx[a]] = sol[a, 0]
        inside = True
        for i in range(n):
            if d[i] < lo[i] - 1e-12 or d[i] > hi[i] + 1e-12:
                inside = False
        if not inside:
            continue
        value = 0.0
        for i in range(n):
            value += g[i] * d[i]
            for j in range(n):
                value += 0.5 * d[i] * h[i, j] * d[j]
        if value < best:
            best = value
            best_d[:] = d
            best_free[:] = free
    return best_d, best_free


@_njit  # type: ignore[untyped-decorator]
def control_box(
    x: NDArray[np.float64],
    command_index: NDArray[np.int64],
    low: NDArray[np.float64],
    high: NDArray[np.float64],
    step: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The controls' box at state ``x`` (see the module notes)."""
    m = command_index.shape[0]
    lo, hi = np.empty(m), np.empty(m)
    for i in range(m):
        c = x[command_index[i]]
        lo[i] = max(-step[i], low[i] - c)
        hi[i] = min(step[i], high[i] - c)
        if lo[i] > hi[i]:  # a command more than a step outside its range: back at full step
            lo[i] = hi[i] = -step[i] if c > high[i] else step[i]
    return lo, hi


@_njit  # type: ignore[untyped-decorator]
def hinges(
    x: NDArray[np.float64],
    soft: NDArray[np.float64],
    stall: NDArray[np.float64],
    gx: NDArray[np.float64],
    hxx: NDArray[np.float64],
) -> float:
    """The hinge penalties at ``x``; their gradient and Gauss-Newton Hessian are added to
    ``gx`` and ``hxx``."""
    cost = 0.0
    for a in range(soft.shape[0]):
        i = int(soft[a, 0])
        lo, hi, w = soft[a, 1], soft[a, 2], soft[a, 3]
        r = x[i] - hi if x[i] > hi else (x[i] - lo if x[i] < lo else 0.0)
        if r != 0.0:
            cost += w * r * r
            gx[i] += 2.0 * w * r
            hxx[i, i] += 2.0 * w
    if stall[6] > 0.0:
        ti, xi, zi = int(stall[0]), int(stall[1]), int(stall[2])
        vx, vz = x[xi], x[zi]
        v2 = vx * vx + vz * vz
        speed = math.sqrt(v2)
        if speed > stall[4]:
            f = min((speed - stall[4]) / (stall[5] - stall[4]), 1.0)
            w = stall[6] * f * f * (3.0 - 2.0 * f)
            r = x[ti] - math.atan2(vz, vx) - stall[3]
            if r > 0.0:
                cost += w * r * r
                # d alpha / d(theta, x', z') = (1, z'/V^2, -x'/V^2); the speed's weight held
                jac = ((ti, 1.0), (xi, vz / v2), (zi, -vx / v2))
                for p, jp in jac:
                    gx[p] += 2.0 * w * r * jp
                    for q, jq in jac:
                        hxx[p, q] += 2.0 * w * jp * jq
    return cost


@_njit  # type: ignore[untyped-decorator]
def stage_terms(
    cost: float,
    x: NDArray[np.float64],
    k: int,
    reference: NDArray[np.float64],
    weights: NDArray[np.float64],
    clock: NDArray[np.int64],
    path_table: NDArray[np.float64],
    gx: NDArray[np.float64],
    hxx: NDArray[np.float64],
    derivatives: bool,
) -> float:
    """``cost`` plus knot ``k``'s ``sum_i W_ki (x_i - r_i)^2``; with ``derivatives`` (then the
    cost is returned as given) its gradient and Gauss-Newton Hessian added to ``gx``, ``hxx``.

    Free timing (``clock`` = ``(c, i_1 .. i_p)``, at the knots before the last): the states
    ``i_j`` are measured against the path at the state's own clock ``tau = x_c`` instead of at
    the knot's time, ``r_j(tau)`` linear in ``path_table`` (rows ``(t, r_1 .. r_p)`` on a
    uniform grid, held at its ends), so the residual's derivative in tau is ``-r_j'(tau)``.
    """
    timed = clock.shape[0] > 0 and k < reference.shape[0] - 1
    if not timed:
        for i in range(x.shape[0]):
            if derivatives:
                gx[i] += 2.0 * weights[k, i] * (x[i] - reference[k, i])
                hxx[i, i] += 2.0 * weights[k, i]
            else:
                e = x[i] - reference[k, i]
                cost += weights[k, i] * e * e
        return cost
    c = clock[0]
    tau = x[c]
    rows = path_table.shape[0]
    t0 = path_table[0, 0]
    h = path_table[1, 0] - t0
    place = (tau - t0) / h
    if place <= 0.0:
        j, frac, slopes = 0, 0.0, False
    elif place >= rows - 1:
        j, frac, slopes = rows - 1, 0.0, False
    else:
        j = int(place)  # place > 0: the floor
        frac, slopes = tau - path_table[j, 0], True
    for i in range(x.shape[0]):
        column = -1
        for a in range(1, clock.shape[0]):
            if clock[a] == i:
                column = a
        if column < 0:
            r, slope = reference[k, i], 0.0
        else:
            slope = (path_table[j + 1, column] - path_table[j, column]) / h if slopes else 0.0
            r = path_table[j, column] + slope * frac
        w, e = weights[k, i], x[i] - r
        if derivatives:
            gx[i] += 2.0 * w * e
            hxx[i, i] += 2.0 * w
            if slope != 0.0:
                gx[c] -= 2.0 * w * e * slope
                hxx[i, c] -= 2.0 * w * slope
                hxx[c, i] -= 2.0 * w * slope
                hxx[c, c] += 2.0 * w * slope * slope
        else:
            cost += w * e * e
    return cost


@_njit  # type: ignore[untyped-decorator]
def total_cost(
    xs: NDArray[np.float64],
    us: NDArray[np.float64],
    reference: NDArray[np.float64],
    weights: NDArray[np.float64],
    control_weights: NDArray[np.float64],
    soft: NDArray[np.float64],
    stall: NDArray[np.float64],
    clock: NDArray[np.int64],
    path_table: NDArray[np.float64],
) -> float:
    """J of the module notes."""
    n_knots, m = us.shape
    n = xs.shape[1]
    gx, hxx = np.zeros(n), np.zeros((n, n))
    cost = 0.0
    for k in range(n_knots):
        for i in range(m):
            cost += control_weights[k, i] * us[k, i] * us[k, i]
    for k in range(1, n_knots + 1):
        cost = stage_terms(cost, xs[k], k, reference, weights, clock, path_table, gx, hxx, False)
        cost += hinges(xs[k], soft, stall, gx, hxx)
    return cost


@_njit  # type: ignore[untyped-decorator]
def rollout(
    knot: Any, dynamics: Any, x0: NDArray[np.float64], us: NDArray[np.float64], xs: NDArray[np.float64]
) -> None:
    """``xs[k+1] = f(xs[k], us[k])`` from ``x0``."""
    xs[0] = x0
    for k in range(us.shape[0]):
        knot(xs[k], us[k], dynamics, xs[k + 1])


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True, parallel=True)  # type: ignore[untyped-decorator]
def linearize(
    knot: Any,
    dynamics: Any,
    xs: NDArray[np.float64],
    us: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    rolled_out: bool = False,
) -> None:
    """The knot map's Jacobians at every knot, by forward differences, into ``a`` and ``b``.
    ``rolled_out``: ``xs`` is the rollout of ``us`` (then ``xs[k+1]`` is the knot's value, not
    evaluated again)."""
    n_knots, m = us.shape
    n = xs.shape[1]
    for k in numba.prange(n_knots):
        f0, f1 = np.empty(n), np.empty(n)
        if rolled_out:
            f0[:] = xs[k + 1]
        else:
            knot(xs[k], us[k], dynamics, f0)
        for j in range(n + m):
            x, u = xs[k].copy(), us[k].copy()
            if j < n:
                e = FD_STEP * max(1.0, abs(x[j]))
                x[j] += e
            else:
                e = FD_STEP * max(1.0, abs(u[j - n]))
                u[j - n] += e
            knot(x, u, dynamics, f1)
            for i in range(n):
                slope = (f1[i] - f0[i]) / e
                if j < n:
                    a[k, i, j] = slope
                else:
                    b[k, i, j - n] = slope


@_njit  # type: ignore[untyped-decorator]
def backward(
    xs: NDArray[np.float64],
    us: NDArray[np.float64],
    reference: NDArray[np.float64],
    weights: NDArray[np.float64],
    control_weights: NDArray[np.float64],
    soft: NDArray[np.float64],
    stall: NDArray[np.float64],
    clock: NDArray[np.int64],
    path_table: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    mu: float,
    command_index: NDArray[np.int64],
    low: NDArray[np.float64],
    high: NDArray[np.float64],
    step: NDArray[np.float64],
    feedforward: NDArray[np.float64],
    gains: NDArray[np.float64],
) -> tuple[float, float]:
    """The backward pass: each knot's feed-forward and gains; returns the predicted change of
    the cost as (linear, quadratic) coefficients of the line-search step."""
    n_knots, m = us.shape
    n = xs.shape[1]
    vx, vxx = np.zeros(n), np.zeros((n, n))
    stage_terms(0.0, xs[n_knots], n_knots, reference, weights, clock, path_table, vx, vxx, True)
    hinges(xs[n_knots], soft, stall, vx, vxx)
    d1 = d2 = 0.0
    for k in range(n_knots - 1, -1, -1):
        ak, bk = a[k], b[k]
        qx, qu = tmat_vec(ak, vx), tmat_vec(bk, vx)
        va, vb = mat_mul(vxx, ak), mat_mul(vxx, bk)
        qxx, quu, qux = tmat_mul(ak, va), tmat_mul(bk, vb), tmat_mul(bk, va)
        for i in range(m):
            qu[i] += 2.0 * control_weights[k, i] * us[k, i]
            quu[i, i] += 2.0 * control_weights[k, i]
        regular = quu.copy()
        for i in range(m):
            regular[i, i] += mu
        lo, hi = control_box(xs[k], command_index, low, high, step)
        for i in range(m):
            lo[i] -= us[k, i]
            hi[i] -= us[k, i]
        d, free = box_qp(regular, qu, lo, hi)
        gain = np.zeros((m, n))
        idx = np.where(free)[0]
        f = idx.shape[0]
        if f > 0:
            hf, rf = np.empty((f, f)), np.empty((f, n))
            for i in range(f):
                rf[i] = qux[idx[i]]
                for j in range(f):
                    hf[i, j] = regular[idx[i], idx[j]]
            kf = -lin_solve(hf, rf)
            for i in range(f):
                gain[idx[i]] = kf[i]
        feedforward[k] = d
        gains[k] = gain
        quu_d = mat_vec(quu, d)
        for i in range(m):
            d1 += d[i] * qu[i]
            d2 += 0.5 * d[i] * quu_d[i]
        vx = qx + tmat_vec(gain, quu_d) + tmat_vec(gain, qu) + tmat_vec(qux, d)
        kq = tmat_mul(gain, qux)
        vxx = qxx + tmat_mul(gain, mat_mul(quu, gain)) + kq + kq.T
        vxx = 0.5 * (vxx + vxx.T)
        if k >= 1:
            stage_terms(0.0, xs[k], k, reference, weights, clock, path_table, vx, vxx, True)
            hinges(xs[k], soft, stall, vx, vxx)
    return d1, d2


@_njit  # type: ignore[untyped-decorator]
def forward(
    knot: Any,
    dynamics: Any,
    x0: NDArray[np.float64],
    xs: NDArray[np.float64],
    us: NDArray[np.float64],
    feedforward: NDArray[np.float64],
    gains: NDArray[np.float64],
    alpha: float,
    command_index: NDArray[np.int64],
    low: NDArray[np.float64],
    high: NDArray[np.float64],
    step: NDArray[np.float64],
    new_xs: NDArray[np.float64],
    new_us: NDArray[np.float64],
    reference: NDArray[np.float64],
    weights: NDArray[np.float64],
    control_weights: NDArray[np.float64],
    soft: NDArray[np.float64],
    stall: NDArray[np.float64],
    clock: NDArray[np.int64],
    path_table: NDArray[np.float64],
    limit: float,
) -> bool:
    """The nonlinear rollout of ``us + alpha k + K (x - xs)``, clamped to the box; False if
    it left the finite numbers, or once the cost of the knots rolled out so far exceeds
    ``limit`` (every term of J is at least zero, so the rest cannot bring it back: the line
    search's verdict on that step is known, and the rest of its rollout is not needed)."""
    n_knots, m = us.shape
    n = xs.shape[1]
    gx, hxx = np.zeros(n), np.zeros((n, n))
    so_far = 0.0
    new_xs[0] = x0
    for k in range(n_knots):
        u = us[k] + alpha * feedforward[k] + mat_vec(gains[k], new_xs[k] - xs[k])
        lo, hi = control_box(new_xs[k], command_index, low, high, step)
        for i in range(m):
            u[i] = min(max(u[i], lo[i]), hi[i])
        new_us[k] = u
        knot(new_xs[k], u, dynamics, new_xs[k + 1])
        for i in range(n):
            if not math.isfinite(new_xs[k + 1, i]):
                return False
        for i in range(m):
            so_far += control_weights[k, i] * u[i] * u[i]
        so_far = stage_terms(
            so_far, new_xs[k + 1], k + 1, reference, weights, clock, path_table, gx, hxx, False
        )
        so_far += hinges(new_xs[k + 1], soft, stall, gx, hxx)
        if so_far > limit:
            return False
    return True


def solve(
    knot: Callable[..., None],
    dynamics: Any,
    x0: NDArray[np.float64],
    states: NDArray[np.float64],
    controls: NDArray[np.float64],
    cost: Cost,
    bounds: Bounds,
    *,
    iterations: int = 100,
    tolerance: float = 1e-6,
    feasible: bool = True,
    progress: Callable[[int, float], None] | None = None,
    final_gains: bool = True,
) -> Solution:
    """Minimise the cost from the guess ``(states, controls)`` (see the module notes).

    ``feasible``: the states are the rollout of the controls from ``x0`` (they are rolled
    out again here); otherwise the first pass makes them so. Stops when an accepted step
    lowers the cost by less than ``tolerance`` of it, when ``mu`` exceeds its bound, or after
    ``iterations``. ``progress(iteration, cost)`` is called after each iteration.
    ``final_gains``: the feedback
    gains of the final trajectory (one more linearisation); else NaN (a continuation's
    intermediate solve needs only its trajectory).
    """
    xs = np.array(states, dtype=np.float64)
    us = np.array(controls, dtype=np.float64)
    x0 = np.asarray(x0, dtype=np.float64)
    n_knots, m = us.shape
    n = xs.shape[1]
    arrays = cost.arrays()
    box = bounds.arrays()
    rolled_out = feasible  # xs is the rollout of us
    if feasible:
        rollout(knot, dynamics, x0, us, xs)
        current = total_cost(xs, us, *arrays)
    else:
        current = math.inf
    a, b = np.zeros((n_knots, n, n)), np.zeros((n_knots, n, m))
    feedforward, gains = np.zeros((n_knots, m)), np.zeros((n_knots, m, n))
    new_xs, new_us = np.zeros_like(xs), np.zeros_like(us)
    mu = 1e-6
    history: list[float] = []
    stopped = "iterations"

    moved = True  # the trajectory moved since the last linearisation (a rejected step keeps it)
    for iteration in range(iterations):
        if moved:
            linearize(knot, dynamics, xs, us, a, b, rolled_out)
        d1, d2 = backward(xs, us, *arrays, a, b, mu, *box, feedforward, gains)
        accepted, trial = False, current
        for alpha in (0.0,) if math.isinf(current) else LINE_SEARCH:
            predicted = -(alpha * d1 + alpha * alpha * d2)
            # A step is accepted below min(current, current - ARMIJO predicted); a rollout
            # whose partial cost passes that (with a margin far above the sums' rounding,
            # n eps of J) is abandoned: the same verdict, the same bits.
            limit = min(current, current - ARMIJO * predicted) * (1.0 + ABANDON_MARGIN)
            if not forward(
                knot, dynamics, x0, xs, us, feedforward, gains, alpha, *box, new_xs, new_us, *arrays, limit
            ):
                continue
            trial = total_cost(new_xs, new_us, *arrays)
            if math.isinf(current) or (trial < current and current - trial > ARMIJO * predicted):
                accepted = True
                break
        moved = accepted
        if accepted:
            rolled_out = True
            gain = (current - trial) / current if math.isfinite(current) else 1.0
            xs, new_xs = new_xs, xs
            us, new_us = new_us, us
            current = trial
            history.append(current)
            mu = max(mu / 3.0, MU_MIN)
            if progress is not None:
                progress(iteration, current)
            if 0.0 <= gain < tolerance:
                stopped = "converged"
                break
        else:
            mu *= 10.0
            if mu > MU_MAX:
                stopped = "no descent"
                break
    if math.isinf(current):
        raise ValueError("the first rollout left the finite numbers")
    # The gains of the final trajectory (the last backward pass was around the previous one).
    if not final_gains:
        gains[:] = math.nan
    else:
        if moved:
            linearize(knot, dynamics, xs, us, a, b, rolled_out)
        backward(xs, us, *arrays, a, b, MU_MIN, *box, feedforward, gains)
    return Solution(xs, us, gains, current, tuple(history), stopped)


@numba.njit(cache=False, fastmath=False, error_model="numpy", nogil=True)  # type: ignore[untyped-decorator]
def lqr_gains(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    q: NDArray[np.float64],
    r: NDArray[np.float64],
    terminal: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The finite-horizon discrete LQR's gains ``u_k = K_k x_k`` of ``x_{k+1} = A_k x_k + B_k u_k``
    with the stage cost ``x_k'Q_k x_k + u'Ru`` (``q``: one ``Q_k`` per tick) and ``x_N' P x_N``:
    the Riccati recursion backward, ``K = -(R + B'PB)^-1 B'PA``, ``P = Q_k + K'RK + (A + BK)' P
    (A + BK)`` (the Joseph form)."""
    ticks, n, m = b.shape
    gains = np.zeros((ticks, m, n))
    p = terminal.copy()
    for k in range(ticks - 1, -1, -1):
        pb = mat_mul(p, b[k])
        gain = -lin_solve(r + tmat_mul(b[k], pb), tmat_mul(pb, a[k]))
        gains[k] = gain
        closed = a[k] + mat_mul(b[k], gain)
        p = q[k] + tmat_mul(gain, mat_mul(r, gain)) + tmat_mul(closed, mat_mul(p, closed))
        p = 0.5 * (p + p.T)
    return gains
