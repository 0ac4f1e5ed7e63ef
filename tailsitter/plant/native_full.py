"""The full-envelope aerodynamics compiled as a native ``mjcb_control`` (numba ``@cfunc``).

The Python adapter, :class:`tailsitter.plant.callback.FullEnvelopeCallback` with
:func:`~tailsitter.plant.callback.apply_body_wrench`, is the specification; this kernel reads
the same state, evaluates the strips with the compiled
:func:`tailsitter.aero.native_strips.strip_loads` (bit-identical to
:func:`~tailsitter.aero.segments.segment_wrench`) and writes the same ``xfrc_applied`` bit for
bit (``tests/test_native_strips.py``). Built like the hover kernel, :mod:`tailsitter.plant.native`
(its struct offsets, its pointer casts), and like it, it knows only what the model it is called
with carries:

- **Per vehicle**, the model's second numeric field,
  :data:`~tailsitter.plant.model.NATIVE_STRIPS_NUMERIC_NAME` (:func:`write_numeric` fills it):
  a magic number, the indices it reads, the airframe's own CoM, the steady wind (world frame,
  ENU, m/s; :func:`write_wind` changes it), the sizes, then the arrays of
  :func:`~tailsitter.aero.native_strips.pack` (scalars, strip rows, the section tables). A model
  without it, or with any other first value, is left alone.
- **Per MuJoCo build**, the struct offsets of :func:`tailsitter.plant.native.struct_offsets`
  and that of ``qvel`` (:func:`full_offsets`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from tailsitter.aero import native_strips
from tailsitter.aero.segments import SegmentModel
from tailsitter.plant import native
from tailsitter.plant.model import NATIVE_STRIPS_NUMERIC_NAME as NUMERIC_NAME
from tailsitter.plant.model import NATIVE_STRIPS_NUMERIC_SIZE as NUMERIC_SIZE
from tailsitter.plant.model import ModelHandles

MAGIC = 20151201.0  # the second numeric's first value: "full-envelope strips of ours, version 1"
HEADER = 32  # values before the packed arrays
# Header slots.
BODY, ACTUATOR, ACT, LEFT, RIGHT, RUDDER, QVEL = 1, 2, 3, 4, 5, 6, 7
COM = 8  # 3 values
WIND = 11  # 3 values, world frame (ENU), m/s
ROWS, LIFT_KNOTS, DRAG_KNOTS = 14, 15, 16  # counts


def numeric_values(
    handles: ModelHandles, segments: SegmentModel, wind_enu: Sequence[float] = (0.0, 0.0, 0.0)
) -> list[float]:
    """The kernel's per-vehicle numbers, in the order it reads them (indices as floats)."""
    arrays = native_strips.pack(segments)
    left, right, rudder = handles.surface_qpos
    header = [0.0] * HEADER
    header[0] = MAGIC
    header[BODY], header[ACTUATOR], header[ACT] = (
        float(handles.airframe_body),
        float(handles.thrust_actuator),
        float(handles.thrust_act),
    )
    header[LEFT], header[RIGHT], header[RUDDER] = float(left), float(right), float(rudder)
    header[QVEL] = float(handles.root_qvel)
    header[COM : COM + 3] = [float(c) for c in handles.airframe_ipos]
    header[WIND : WIND + 3] = [float(w) for w in wind_enu]
    header[ROWS] = float(arrays.rows.shape[0])
    header[LIFT_KNOTS] = float(arrays.lift_knots.shape[0])
    header[DRAG_KNOTS] = float(arrays.drag_knots.shape[0])
    values = list(header)
    values.extend(arrays.scalars.tolist())
    for array in (arrays.rows, arrays.lift_knots, arrays.lift_coefficients, arrays.drag_knots):
        values.extend(array.ravel().tolist())
    values.extend(arrays.drag_coefficients.ravel().tolist())
    return values


def _field(model: mujoco.MjModel) -> Any:
    numeric = model.numeric(NUMERIC_NAME)
    if numeric.id != 1 or len(numeric.data) != NUMERIC_SIZE:
        raise ValueError(f"{NUMERIC_NAME} must be the model's second numeric, of size {NUMERIC_SIZE}")
    start = int(model.numeric_adr[1])
    return model.numeric_data[start : start + NUMERIC_SIZE]


def write_numeric(
    model: mujoco.MjModel,
    handles: ModelHandles,
    segments: SegmentModel,
    wind_enu: Sequence[float] = (0.0, 0.0, 0.0),
) -> None:
    """Fill the model's :data:`NUMERIC_NAME` field (built empty by ``build_spec``)."""
    values = numeric_values(handles, segments, wind_enu)
    if len(values) > NUMERIC_SIZE:
        raise ValueError(f"{len(values)} values do not fit in {NUMERIC_NAME} ({NUMERIC_SIZE})")
    field = _field(model)
    field[:] = 0.0
    field[: len(values)] = values


def write_wind(model: mujoco.MjModel, wind_enu: Sequence[float]) -> None:
    """The steady wind the kernel blows (world frame, ENU, m/s): ``FullEnvelopeCallback.wind_enu``."""
    field = _field(model)
    field[WIND : WIND + 3] = [float(w) for w in wind_enu]


@dataclasses.dataclass(frozen=True)
class FullOffsets:
    """The hover kernel's struct offsets and that of ``mjData.qvel``, bytes."""

    base: native.StructOffsets
    qvel: int


def full_offsets(model: mujoco.MjModel, data: mujoco.MjData) -> FullOffsets:
    """The offsets, found in ``model`` and ``data`` (qvel is the slot before act's)."""
    qvel = native._pointer_offsets(data._address, {"qvel": (data.qvel.ctypes.data, data.act.ctypes.data, -1)})
    return FullOffsets(native.struct_offsets(model, data), qvel["qvel"])


@functools.cache
def build_full_offsets(version: str) -> FullOffsets:
    """:func:`full_offsets` of this MuJoCo build (``version`` the cache key), found once on a
    probe Pogo model (as :func:`tailsitter.plant.native.build_offsets`)."""
    from tailsitter.params import load_vehicle
    from tailsitter.plant.model import build_model

    model, _ = build_model(load_vehicle("pogo"))
    return full_offsets(model, mujoco.MjData(model))


@functools.cache
def full_kernel(offsets: FullOffsets) -> Any:
    """The compiled callback for these offsets (compiled once per process and offsets); pass its
    ``.ctypes`` to ``mujoco.set_mjcb_control``."""
    import numba
    from numba import types

    doubles, longs, ints = (native._pointer_cast(t) for t in (types.float64, types.int64, types.int32))
    o = offsets.base
    nnumeric, numeric_adr, numeric_data = o.nnumeric, o.numeric_adr, o.numeric_data
    gainprm, ngain = o.actuator_gainprm, o.ngain
    qpos_at, qvel_at, act_at, xmat_at, xfrc_at = o.qpos, offsets.qvel, o.act, o.xmat, o.xfrc_applied
    n_scalars, width, header = native_strips.N_SCALARS, native_strips.ROW_WIDTH, HEADER
    strip_loads = native_strips.strip_loads
    write = native.body_wrench_writer()

    # Every read mirrors FullEnvelopeCallback._inputs and __call__, then apply_body_wrench.
    @numba.cfunc(types.void(types.intp, types.intp), nopython=True)  # type: ignore[untyped-decorator]
    def full(m: int, d: int) -> None:
        if ints(m + nnumeric)[0] < 2:
            return
        adr = ints(longs(m + numeric_adr)[0])[1]
        start = longs(m + numeric_data)[0] + 8 * adr
        k = doubles(start)
        if k[0] != MAGIC:
            return  # not one of ours
        n_rows, n_lift, n_drag = int(k[ROWS]), int(k[LIFT_KNOTS]), int(k[DRAG_KNOTS])
        at = start + 8 * header
        scalars = numba.carray(doubles(at), (n_scalars,))
        at += 8 * n_scalars
        rows = numba.carray(doubles(at), (n_rows, width))
        at += 8 * n_rows * width
        lift_knots = numba.carray(doubles(at), (n_lift,))
        at += 8 * n_lift
        lift_coefficients = numba.carray(doubles(at), (max(n_lift - 1, 0), 4))
        at += 8 * 4 * max(n_lift - 1, 0)
        drag_knots = numba.carray(doubles(at), (n_drag,))
        at += 8 * n_drag
        drag_coefficients = numba.carray(doubles(at), (max(n_drag - 1, 0), 4))
        body, actuator, act_i, i = int(k[BODY]), int(k[ACTUATOR]), int(k[ACT]), int(k[QVEL])
        qpos = doubles(longs(d + qpos_at)[0])
        qv = doubles(longs(d + qvel_at)[0])
        act = doubles(longs(d + act_at)[0])
        gain = doubles(longs(m + gainprm)[0])
        r = doubles(longs(d + xmat_at)[0] + 72 * body)
        vx, vy, vz = qv[i], qv[i + 1], qv[i + 2]
        wx, wy, wz = k[WIND], k[WIND + 1], k[WIND + 2]
        u = r[0] * vx + r[3] * vy + r[6] * vz
        v = r[1] * vx + r[4] * vy + r[7] * vz
        w = r[2] * vx + r[5] * vy + r[8] * vz
        bx = r[0] * wx + r[3] * wy + r[6] * wz
        by = r[1] * wx + r[4] * wy + r[7] * wz
        bz = r[2] * wx + r[5] * wy + r[8] * wz
        thrust = gain[actuator * ngain] * act[act_i]
        fx, fy, fz, mx, my, mz = strip_loads(
            rows, scalars, lift_knots, lift_coefficients, drag_knots, drag_coefficients,
            u, v, w, qv[i + 3], qv[i + 4], qv[i + 5], bx, by, bz, thrust,
            qpos[int(k[LEFT])], qpos[int(k[RIGHT])], qpos[int(k[RUDDER])], np.empty((0, 3)),
        )  # fmt: skip
        out = doubles(longs(d + xfrc_at)[0] + 48 * body)
        write(out, r, k[COM], k[COM + 1], k[COM + 2], fx, fy, fz, mx, my, mz)  # about its CoM

    return full
