"""The ``mjcb_control`` adapters: aerodynamic loads into MuJoCo.

The simulator installs an adapter around each ``mj_step`` call through
:func:`tailsitter.plant.mjcb.installed` (after compiling, and never while compiling). An
adapter acts only on the model and data it was built for; for any other it calls the
callback it replaced, so a user's own callback keeps working on the user's own models.

The adapter reads the motor state and the servo angles from MuJoCo, evaluates the pure
aerodynamic functions and writes the resulting force and moment into ``xfrc_applied`` of
the airframe. The loads are computed at the surfaces (force points from
:class:`~tailsitter.aero.hover.HoverGeometry`) and moved to the airframe's own centre of
mass, which is what ``xfrc_applied`` expects: the same rigid-body wrench. They go on the
airframe, not on the surface bodies, so the servos carry no aerodynamic hinge moment (ideal
servos). Written with plain floats and array views resolved once: no numpy temporaries per
step (this runs at the physics rate).
"""

from __future__ import annotations

from typing import Any

import mujoco

from tailsitter.aero.hover import HoverCoefficients, surface_forces, surface_wrench
from tailsitter.aero.segments import SegmentModel, segment_wrench
from tailsitter.plant.mjcb import ControlCallback
from tailsitter.plant.model import ModelHandles


def apply_body_wrench(
    xfrc: Any,
    rot: list[float],
    com: tuple[float, float, float],
    fx: float,
    fy: float,
    fz: float,
    mx: float,
    my: float,
    mz: float,
) -> None:
    """Write a body-frame force and moment about the vehicle CM (the body origin) into the
    airframe's ``xfrc_applied`` row: world frame, moment about the airframe body's own CoM
    ``com`` (``M_c = M_0 - c x F``). ``rot`` is the body-to-world matrix, row-major."""
    cx, cy, cz = com
    mx -= cy * fz - cz * fy
    my -= cz * fx - cx * fz
    mz -= cx * fy - cy * fx
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    xfrc[0] = r00 * fx + r01 * fy + r02 * fz
    xfrc[1] = r10 * fx + r11 * fy + r12 * fz
    xfrc[2] = r20 * fx + r21 * fy + r22 * fz
    xfrc[3] = r00 * mx + r01 * my + r02 * mz
    xfrc[4] = r10 * mx + r11 * my + r12 * mz
    xfrc[5] = r20 * mx + r21 * my + r22 * mz


# The names of HoverAeroCallback.loads(), in its order: the left and right elevon normal forces
# and the rudder side force, body frame, N (also the log's columns and the display's arrows).
HOVER_LOAD_NAMES = ("elevon_left_fz_n", "elevon_right_fz_n", "rudder_fy_n")


class HoverAeroCallback:
    """The paper's hover model (Sec. II): elevon and rudder loads in the propeller slipstream.

    The propeller's own thrust and torque are MuJoCo actuators; this adds the surfaces.
    Thrust is read from the motor's activation as MuJoCo's fixed-gain actuator computes it
    (``gain * act``), the value the current step applies.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        handles: ModelHandles,
        coefficients: HoverCoefficients,
    ):
        self.previous: ControlCallback | None = None
        self._model = model
        self._data = data
        self._k = coefficients
        self._act = data.act
        self._qpos = data.qpos
        self._xmat = data.xmat[handles.airframe_body]
        self._xfrc = data.xfrc_applied[handles.airframe_body]
        self._thrust_act = handles.thrust_act
        self._max_thrust = float(model.actuator_gainprm[handles.thrust_actuator, 0])
        self._left, self._right, self._rudder = handles.surface_qpos
        self._com = handles.airframe_ipos

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if model is not self._model or data is not self._data:
            if self.previous is not None:
                self.previous(model, data)
            return
        q = self._qpos.tolist()  # Python floats: numpy scalars would triple the cost
        fx, fy, fz, mx, my, mz = surface_wrench(
            self._k,
            self._max_thrust * self._act.item(self._thrust_act),
            q[self._left],
            q[self._right],
            q[self._rudder],
        )
        apply_body_wrench(self._xfrc, self._xmat.tolist(), self._com, fx, fy, fz, mx, my, mz)

    def loads(self) -> dict[str, float]:
        """The surface loads at the current state, body frame: N at the load sites, for display."""
        q = self._qpos.tolist()
        fzl, fzr, fy, _, _, _ = surface_forces(
            self._k,
            self._max_thrust * self._act.item(self._thrust_act),
            q[self._left],
            q[self._right],
            q[self._rudder],
        )
        return dict(zip(HOVER_LOAD_NAMES, (fzl, fzr, fy), strict=True))


Vec3 = tuple[float, float, float]
_Inputs = tuple[Vec3, Vec3, Vec3, float, Vec3, list[float]]


class FullEnvelopeCallback:
    """The segmented wing and fins at any angle of attack (:mod:`tailsitter.aero.segments`).

    Reads the airframe's velocity (the free joint's world linear velocity, rotated into the
    body) and body rates, the servo angles and the motor state; ``wind_enu`` is the steady
    wind in the world frame, m/s.
    """

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, handles: ModelHandles, segments: SegmentModel
    ):
        self.previous: ControlCallback | None = None
        self.wind_enu = (0.0, 0.0, 0.0)
        self._model = model
        self._data = data
        self.segments = segments
        self._act = data.act
        self._qpos = data.qpos
        self._qvel = data.qvel
        self._xmat = data.xmat[handles.airframe_body]
        self._xfrc = data.xfrc_applied[handles.airframe_body]
        self._thrust_act = handles.thrust_act
        self._max_thrust = float(model.actuator_gainprm[handles.thrust_actuator, 0])
        self._surfaces = handles.surface_qpos
        self._v0 = handles.root_qvel
        self._com = handles.airframe_ipos

    def _inputs(self) -> _Inputs:
        q = self._qpos.tolist()
        qv = self._qvel.tolist()
        r = self._xmat.tolist()
        i = self._v0
        vx, vy, vz = qv[i], qv[i + 1], qv[i + 2]
        wx, wy, wz = self.wind_enu
        # Body components of a world vector: R^T v.
        velocity = (
            r[0] * vx + r[3] * vy + r[6] * vz,
            r[1] * vx + r[4] * vy + r[7] * vz,
            r[2] * vx + r[5] * vy + r[8] * vz,
        )
        wind = (
            r[0] * wx + r[3] * wy + r[6] * wz,
            r[1] * wx + r[4] * wy + r[7] * wz,
            r[2] * wx + r[5] * wy + r[8] * wz,
        )
        left, right, rudder = self._surfaces
        return (
            velocity,
            (qv[i + 3], qv[i + 4], qv[i + 5]),
            wind,
            self._max_thrust * self._act.item(self._thrust_act),
            (q[left], q[right], q[rudder]),
            r,
        )

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if model is not self._model or data is not self._data:
            if self.previous is not None:
                self.previous(model, data)
            return
        velocity, rates, wind, thrust, deflections, r = self._inputs()
        fx, fy, fz, mx, my, mz = segment_wrench(self.segments, velocity, rates, wind, thrust, deflections)
        apply_body_wrench(self._xfrc, r, self._com, fx, fy, fz, mx, my, mz)

    def loads(self) -> dict[str, float]:
        """Each segment's force at the current state, body frame, N (for display)."""
        velocity, rates, wind, thrust, deflections, _ = self._inputs()
        forces: list[float] = []
        segment_wrench(self.segments, velocity, rates, wind, thrust, deflections, forces)
        out: dict[str, float] = {}
        for k, segment in enumerate(self.segments.segments):
            for axis, value in zip("xyz", forces[3 * k : 3 * k + 3], strict=True):
                out[f"{segment.name}_f{axis}_n"] = value
        return out
