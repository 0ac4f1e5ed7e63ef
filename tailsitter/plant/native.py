"""The paper's hover aerodynamics compiled as a native ``mjcb_control`` (numba ``@cfunc``).

The Python adapter (:class:`tailsitter.plant.callback.HoverAeroCallback`) is the
specification; this kernel repeats its arithmetic operation for operation (no fastmath, no
fused multiply-adds: numba compiles without either), so the two give the same
``xfrc_applied`` bit for bit (``tests/test_native.py``). It costs about what bare stepping
does, where the Python callback costs about as much again, and it runs on any thread: under
``mujoco.rollout`` and ``mujoco.batch`` too, where a Python callback holds the GIL.

Why numba: a wheel on PyPI, no compiler on the user's machine (a C extension would need
one), and the kernel stays Python, next to the functions it mirrors.

What the kernel knows comes from the model it is called with, never from the process:

- **Per vehicle**, the model's first numeric field, :data:`NUMERIC_NAME`
  (:func:`write_numeric` fills it after compiling): a magic number, the indices it reads
  and the coefficients of :class:`~tailsitter.aero.hover.HoverCoefficients`. Copies of the
  model (``mujoco.batch``) carry their own; a model without it (any other model in the
  process) is left alone.
- **Per MuJoCo build**, where ``mjModel`` and ``mjData`` keep the fields it reads
  (:func:`struct_offsets`): found by looking for the addresses the Python bindings report
  inside the structs, so a new MuJoCo release needs no edit here. The kernel is compiled
  with them, once per process and set of offsets.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
from typing import Any

import mujoco
import numpy as np

from tailsitter.aero.hover import HoverCoefficients
from tailsitter.plant import mjcb
from tailsitter.plant.model import NATIVE_NUMERIC_NAME as NUMERIC_NAME
from tailsitter.plant.model import NATIVE_NUMERIC_SIZE as NUMERIC_SIZE
from tailsitter.plant.model import ModelHandles

MAGIC = 20060821.0  # the numeric's first value: "this model is a tailsitter of ours, version 1"
_SCAN_CHUNK_BYTES = 256
_SCAN_LIMIT_BYTES = 1 << 22  # mjData holds its solver statistics inline: ~160 kB before qpos


def numeric_values(model: mujoco.MjModel, handles: ModelHandles, k: HoverCoefficients) -> list[float]:
    """The kernel's per-vehicle numbers, in the order it reads them (indices as floats,
    exact below 2^53)."""
    left, right, rudder = handles.surface_qpos
    cx, cy, cz = handles.airframe_ipos
    return [
        MAGIC,
        float(handles.airframe_body),
        float(handles.thrust_actuator),
        float(handles.thrust_act),
        float(left),
        float(right),
        float(rudder),
        k.elevon_force,
        k.elevon_moment,
        k.rudder_force,
        k.rudder_moment,
        k.elevon_x,
        k.elevon_y,
        k.rudder_x,
        k.vs2_per_thrust,
        cx,
        cy,
        cz,
    ]


def write_numeric(model: mujoco.MjModel, handles: ModelHandles, k: HoverCoefficients) -> None:
    """Fill the model's :data:`NUMERIC_NAME` field (built empty by the MJCF) for the kernel."""
    numeric = model.numeric(NUMERIC_NAME)
    if numeric.id != 0 or len(numeric.data) != NUMERIC_SIZE:
        raise ValueError(f"{NUMERIC_NAME} must be the model's first numeric, of size {NUMERIC_SIZE}")
    model.numeric_data[model.numeric_adr[0] : model.numeric_adr[0] + NUMERIC_SIZE] = numeric_values(
        model, handles, k
    )


@dataclasses.dataclass(frozen=True)
class StructOffsets:
    """Byte offsets of the fields the kernel reads, in this MuJoCo build's structs."""

    nnumeric: int
    numeric_adr: int
    numeric_data: int
    actuator_gainprm: int
    ngain: int  # columns of actuator_gainprm (mjNGAIN)
    qpos: int
    act: int
    xmat: int
    xfrc_applied: int


def _pointer_offsets(address: int, targets: dict[str, tuple[int, int, int]]) -> dict[str, int]:
    """Where each field's pointer is stored inside the struct at ``address``.

    ``targets[name] = (array address, neighbour array address, side)``: the field is the slot
    just before (side -1) or after (+1) the one holding its neighbour in the struct. An
    address alone is ambiguous: MuJoCo gives an empty array the address of the array
    allocated next, so empty arrays' slots near a field can hold its address too; a
    non-empty neighbour's address is stored once. Read in small chunks, never more than one
    chunk past the last slot needed."""
    words = np.zeros(0, dtype=np.uint64)
    neighbours: dict[str, list[int]] = {name: [] for name in targets}
    found: dict[str, int] = {}
    while len(found) < len(targets) and 8 * len(words) < _SCAN_LIMIT_BYTES:
        start = len(words)
        chunk = np.frombuffer(ctypes.string_at(address + 8 * start, _SCAN_CHUNK_BYTES), dtype=np.uint64)
        words = np.concatenate([words, chunk])
        for name, (target, neighbour, side) in targets.items():
            slots = neighbours[name]
            slots.extend(start + int(k) for k in np.flatnonzero(chunk == np.uint64(neighbour)))
            if len(slots) > 1:
                raise RuntimeError(
                    f"{name}: its neighbour is stored twice in MuJoCo's struct; use backend = 'python'"
                )
            field = slots[0] + side if slots else -1
            if name not in found and 0 <= field < len(words) and int(words[field]) == target:
                found[name] = 8 * field
    missing = set(targets) - set(found)
    if missing:
        raise RuntimeError(f"cannot find {sorted(missing)} in MuJoCo's structs: use backend = 'python'")
    return found


def _probe(numerics: int) -> mujoco.MjModel:
    extra = "".join(f'<numeric name="n{i}" data="0 0"/>' for i in range(numerics))  # 2 values each
    with mjcb.suspended():  # MuJoCo cannot compile while a Python callback is installed
        return mujoco.MjModel.from_xml_string(
            f"<mujoco><custom>{extra}</custom><worldbody><body><freejoint/><geom size='.1'/>"
            "</body></worldbody></mujoco>"
        )


@functools.cache
def _nnumeric_offset() -> int:
    """Where mjModel counts its numerics: the one int that reads 1 and 3 in probe models with
    1 and 3 numerics of 2 values each (the count of their values, 2 and 6, differs). A
    property of the MuJoCo build, found once per process."""
    one, three = _probe(1), _probe(3)
    a = np.frombuffer(ctypes.string_at(one._address, 4096), dtype=np.int32)
    b = np.frombuffer(ctypes.string_at(three._address, 4096), dtype=np.int32)
    counts = np.flatnonzero((a == 1) & (b == 3))
    if len(counts) != 1:
        raise RuntimeError("cannot find nnumeric in MuJoCo's mjModel: use backend = 'python'")
    return 4 * int(counts[0])


def struct_offsets(model: mujoco.MjModel, data: mujoco.MjData) -> StructOffsets:
    """The offsets, found in ``model`` and ``data`` (they must have actuators with state)."""
    # Each field and the non-empty array stored next to it in MuJoCo's structs.
    pointers = _pointer_offsets(
        model._address,
        {
            "numeric_adr": (model.numeric_adr.ctypes.data, model.numeric_size.ctypes.data, -1),
            "numeric_data": (model.numeric_data.ctypes.data, model.numeric_size.ctypes.data, +1),
            "actuator_gainprm": (model.actuator_gainprm.ctypes.data, model.actuator_biasprm.ctypes.data, -1),
        },
    )
    fields = _pointer_offsets(
        data._address,
        {
            "qpos": (data.qpos.ctypes.data, data.qvel.ctypes.data, -1),
            "act": (data.act.ctypes.data, data.qvel.ctypes.data, +1),
            "xmat": (data.xmat.ctypes.data, data.xquat.ctypes.data, +1),
            "xfrc_applied": (data.xfrc_applied.ctypes.data, data.qfrc_applied.ctypes.data, +1),
        },
    )
    return StructOffsets(
        nnumeric=_nnumeric_offset(),
        ngain=int(model.actuator_gainprm.shape[1]),
        **pointers,
        **fields,
    )


@functools.cache
def build_offsets(version: str) -> StructOffsets:
    """:func:`struct_offsets` of this MuJoCo build (``version``, e.g. ``mujoco.__version__``,
    the cache key), found once on a probe Pogo model: where the structs keep their fields is
    the build's, not the model's, and the scan costs ~20 ms a simulator otherwise."""
    from tailsitter.params import load_vehicle
    from tailsitter.plant.model import build_model

    model, _ = build_model(load_vehicle("pogo"))
    return struct_offsets(model, mujoco.MjData(model))


def _pointer_cast(target: Any) -> Any:
    """A numba intrinsic that turns an integer address into a pointer to ``target``."""
    from numba import types
    from numba.extending import intrinsic

    @intrinsic  # type: ignore[untyped-decorator]
    def cast(typingctx: Any, address: Any) -> Any:
        signature = types.CPointer(target)(types.intp)

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(sig.return_type))

        return signature, codegen

    return cast


@functools.cache
def body_wrench_writer() -> Any:
    """A compiled :func:`tailsitter.plant.callback.apply_body_wrench` for the kernels: a body
    wrench (N, N m) about the body frame origin moved to the airframe's own CoM ``c`` and
    rotated into the world by ``r`` (xmat, row-major), written to ``out`` (its xfrc_applied);
    ``out`` and ``r`` pointers, operation for operation as the Python."""
    import numba

    @numba.njit(fastmath=False)  # type: ignore[untyped-decorator]
    def write(
        out: Any, r: Any, cx: float, cy: float, cz: float,
        fx: float, fy: float, fz: float, mx: float, my: float, mz: float,
    ) -> None:  # fmt: skip
        mx -= cy * fz - cz * fy
        my -= cz * fx - cx * fz
        mz -= cx * fy - cy * fx
        out[0] = r[0] * fx + r[1] * fy + r[2] * fz
        out[1] = r[3] * fx + r[4] * fy + r[5] * fz
        out[2] = r[6] * fx + r[7] * fy + r[8] * fz
        out[3] = r[0] * mx + r[1] * my + r[2] * mz
        out[4] = r[3] * mx + r[4] * my + r[5] * mz
        out[5] = r[6] * mx + r[7] * my + r[8] * mz

    return write


@functools.cache
def hover_kernel(offsets: StructOffsets) -> Any:
    """The compiled callback for these offsets (compiled once per process and offsets, about
    a second); pass its ``.ctypes`` to ``mujoco.set_mjcb_control``."""
    import numba
    from numba import types

    doubles, longs, ints = (_pointer_cast(t) for t in (types.float64, types.int64, types.int32))
    # Plain ints: numba freezes a closure's numbers into the code.
    nnumeric, numeric_adr, numeric_data = offsets.nnumeric, offsets.numeric_adr, offsets.numeric_data
    gainprm, ngain = offsets.actuator_gainprm, offsets.ngain
    qpos_at, act_at, xmat_at, xfrc_at = offsets.qpos, offsets.act, offsets.xmat, offsets.xfrc_applied
    write = body_wrench_writer()

    # (const mjModel*, mjData*) arrive as integer addresses (same registers on x86-64 and
    # arm64); every read below mirrors HoverAeroCallback.__call__ and apply_body_wrench.
    @numba.cfunc(types.void(types.intp, types.intp), nopython=True)  # type: ignore[untyped-decorator]
    def hover(m: int, d: int) -> None:
        if ints(m + nnumeric)[0] < 1:
            return
        adr = ints(longs(m + numeric_adr)[0])[0]
        k = doubles(longs(m + numeric_data)[0] + 8 * adr)
        if k[0] != MAGIC:
            return  # not one of ours
        body, actuator, act_i = int(k[1]), int(k[2]), int(k[3])
        qpos = doubles(longs(d + qpos_at)[0])
        act = doubles(longs(d + act_at)[0])
        gain = doubles(longs(m + gainprm)[0])
        thrust = gain[actuator * ngain] * act[act_i]
        left, right, rudder = qpos[int(k[4])], qpos[int(k[5])], qpos[int(k[6])]
        # surface_forces (Eqs. 3, 13, 14, 16, 19)
        vs2 = k[14] * (thrust if thrust > 0.0 else 0.0)
        fe = k[7] * vs2
        me = k[8] * vs2
        fzl = -fe * left
        fzr = -fe * right
        fy = -k[9] * vs2 * rudder
        myl = me * left
        myr = me * right
        mzr = k[10] * vs2 * rudder
        # surface_wrench
        xe, ye, xr = k[11], k[12], k[13]
        fz = fzl + fzr
        fx = 0.0
        mx = ye * (fzr - fzl)
        my = -xe * fz + myl + myr
        mz = xr * fy + mzr
        r = doubles(longs(d + xmat_at)[0] + 72 * body)
        out = doubles(longs(d + xfrc_at)[0] + 48 * body)
        write(out, r, k[15], k[16], k[17], fx, fy, fz, mx, my, mz)  # about the airframe's CoM

    return hover
