"""Cost of one full-envelope strip evaluation: the Python specification and the compiled kernel.

``segment_wrench(model, ...)`` (:mod:`tailsitter.aero.segments`) against
``NativeStrips(model)(...)`` (:mod:`tailsitter.aero.native_strips`, Python call overhead
included) and the bare compiled :func:`~tailsitter.aero.native_strips.strip_wrench` called from
Python with preallocated arrays, on the same random states in the same run, per section kind.
Each figure is the best of ``--repeats`` passes over ``--states`` states, microseconds per
evaluation. Run by hand:

    python benchmarks/bench_strips.py
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numba
import numpy as np
from numpy.typing import NDArray

from tailsitter import load_vehicle
from tailsitter.aero.native_strips import NativeStrips, pack, strip_loads, strip_wrench
from tailsitter.aero.sections import section_curves
from tailsitter.aero.segments import SegmentModel, segment_wrench
from tailsitter.plant.simulator import Simulator
from tailsitter.state import Command, InitialState

Vec3 = tuple[float, float, float]
State = tuple[Vec3, Vec3, Vec3, float, Vec3]


def states(count: int, seed: int = 1) -> list[State]:
    rng = np.random.default_rng(seed)

    def vec(bound: float) -> Vec3:
        a, b, c = rng.uniform(-bound, bound, 3).tolist()
        return (a, b, c)

    return [(vec(15.0), vec(3.0), vec(5.0), float(rng.uniform(0.0, 6.0)), vec(0.436)) for _ in range(count)]


@numba.njit(cache=False, fastmath=False, error_model="numpy")  # type: ignore[untyped-decorator]
def batch(
    rows: NDArray[np.float64],
    scalars: NDArray[np.float64],
    lift_knots: NDArray[np.float64],
    lift_coefficients: NDArray[np.float64],
    drag_knots: NDArray[np.float64],
    drag_coefficients: NDArray[np.float64],
    inputs: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """:func:`strip_loads` over the rows of ``inputs`` (u v w p q r wx wy wz T dl dr drud), from
    compiled code: the kernel's own cost, without Python's call overhead."""
    none = np.empty((0, 3))
    for i in range(inputs.shape[0]):
        s = inputs[i]
        loads = strip_loads(
            rows, scalars, lift_knots, lift_coefficients, drag_knots, drag_coefficients,
            s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11], s[12], none,
        )  # fmt: skip
        for j in range(6):
            out[i, j] = loads[j]


def best_us(run: Callable[[], None], count: int, repeats: int) -> float:
    """Best of ``repeats`` timed runs, microseconds per evaluation."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return 1e6 * best / count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    todo = states(args.states)
    arrays_in = [tuple(np.array(x, dtype=np.float64) for x in (v, r, w, d)) for v, r, w, _, d in todo]
    thrusts = [s[3] for s in todo]
    out = np.empty(6)
    flat = np.array([[*v, *r, *w, t, *d] for v, r, w, t, d in todo])
    batch_out = np.empty((len(todo), 6))
    params = load_vehicle("pogo")
    for kind in ("naca0012", "generic"):
        model = SegmentModel.from_vehicle(params, section_curves(kind))
        native = NativeStrips(model)
        packed = pack(model)
        native(*todo[0])  # compile outside the timing
        strip_wrench(*packed, *arrays_in[0][:3], thrusts[0], arrays_in[0][3], out)

        def python(model: SegmentModel = model) -> None:
            for state in todo:
                segment_wrench(model, *state)

        def compiled(native: NativeStrips = native) -> None:
            for state in todo:
                native(*state)

        def kernel(packed: tuple[np.ndarray, ...] = packed) -> None:
            for (v, r, w, d), t in zip(arrays_in, thrusts, strict=True):
                strip_wrench(*packed, v, r, w, t, d, out)

        batch(*packed, flat[:1], batch_out)

        def in_compiled_loop(packed: tuple[np.ndarray, ...] = packed) -> None:
            batch(*packed, flat, batch_out)

        py_us = best_us(python, len(todo), args.repeats)
        nat_us = best_us(compiled, len(todo), args.repeats)
        ker_us = best_us(kernel, len(todo), args.repeats)
        loop_us = best_us(in_compiled_loop, len(todo), args.repeats)
        same = all(segment_wrench(model, *st) == tuple(batch_out[i]) for i, st in enumerate(todo[:1000]))
        print(
            f"{kind:9s} {len(model.rows)} strips: python {py_us:7.2f} us, NativeStrips {nat_us:6.2f} us "
            f"(x{py_us / nat_us:.1f}), strip_wrench(arrays, out6) {ker_us:6.2f} us (x{py_us / ker_us:.1f}), "
            f"in a compiled loop {loop_us:5.2f} us (x{py_us / loop_us:.0f}); identical: {same}"
        )
    bare, py_step, nat_step = step_us("none"), step_us("python"), step_us("native")
    print(
        f"mj_step: bare {bare:.2f} us; with the strips, python callback {py_step:.1f} us "
        f"(x{py_step / bare:.1f} bare), native kernel {nat_step:.2f} us (x{nat_step / bare:.2f} bare)"
    )


def step_us(kind: str, steps: int = 5000) -> float:
    """Microseconds per physics step of a hovering start, thrust on: no aerodynamics
    (``"none"``, bare MuJoCo), or the full envelope with the ``"python"`` or ``"native"``
    callback (the Simulator's backends)."""
    aero = "none" if kind == "none" else "full"
    backend = "python" if kind == "python" else "native"
    sim = Simulator(load_vehicle("pogo"), aero=aero, backend=backend)  # type: ignore[arg-type]
    sim.reset(InitialState(position_ned_m=(0.0, 0.0, -50.0), throttle=0.75, on_ground=False))
    command = Command(0.75, 0.05, -0.05, 0.0)
    sim.step(command, 10)
    start = time.perf_counter()
    sim.step(command, steps)
    return 1e6 * (time.perf_counter() - start) / steps


if __name__ == "__main__":
    main()
