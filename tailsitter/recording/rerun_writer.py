"""The Rerun recording of a run (``.rrd``): the aircraft in 3D, its path, forces, and plots.

Written in blocks while the run goes (columns sent with ``send_columns``, then flushed), so
a run that diverges, crashes or is interrupted leaves everything up to its last block on
disk, and :meth:`RerunWriter.close` adds the rest. Rerun is imported only here, only when a
recording is asked for, and always through an explicit ``RecordingStream`` (no global
recording).

Entities (``/world`` is ENU, z up, metres; the simulated time is the ``sim_time`` timeline):

- ``/world/ground``, ``/world/path/commanded`` (static), ``/world/path/actual`` (grows);
- ``/world/vehicle``: the airframe's pose; under it each geom of the MJCF model with its real
  shape and colour, the hinged surfaces (``/world/vehicle/elevon_left`` ...) turning by
  their servo angles, and force arrows (``/world/vehicle/forces/...``, body frame);
- ``/plots/<panel>``: one entity per plot panel of the scenario's layout
  (:mod:`tailsitter.recording.panels`), one series per signal.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from tailsitter import quaternion as quat
from tailsitter.recording.panels import Layout
from tailsitter.recording.run_folder import OutputError

THRUST_ARROW_M_PER_N = 0.05
SURFACE_ARROW_M_PER_N = 0.2
TRAIL_INTERVAL_S = 0.5
TRAIL_MAX_POINTS = 2000
LoadArrows = tuple[tuple[tuple[float, float, float], tuple[str | None, str | None, str | None]], ...]
"""Where aerodynamic loads act (body frame, m) and the log columns of their x, y, z force."""


def _xyzw(q_wxyz: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(q_wxyz)[..., [1, 2, 3, 0]]


def _rotate(q_wxyz: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(q_wxyz, dtype=float))
    return np.asarray(v) @ rot.reshape(3, 3).T


def _time_ns(time_s: NDArray[np.float64]) -> NDArray[Any]:
    # Integer nanoseconds: float seconds would be truncated, not rounded, by Rerun.
    return np.round(np.asarray(time_s) * 1e9).astype(np.int64).astype("timedelta64[ns]")


class RerunWriter:
    """One run's recording: static scene on creation, then rows by :meth:`send`."""

    def __init__(
        self,
        path: Path,
        *,
        application_id: str,
        recording_id: str,
        model: mujoco.MjModel,
        layout: Layout,
        commanded_path_enu: NDArray[np.float64] | None = None,
        load_arrows: LoadArrows = (),
    ):
        import rerun as rr
        import rerun.blueprint as rrb

        self._rr = rr
        self._model = model
        self._layout = layout
        self._loads = load_arrows
        self._rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.failure: str | None = None  # why the file stopped being written (e.g. a full disk)
        self._rec.save(str(path))
        self._rec.send_blueprint(self._blueprint(rrb))
        self._trail: list[NDArray[np.float64]] = []
        self._next_trail_s = 0.0
        self._log_scene(commanded_path_enu)

    # --- static scene ---------------------------------------------------------------

    def _blueprint(self, rrb: Any) -> Any:
        # Every plot over the whole flight (not the viewer's trailing window), its legend in a
        # corner; the plots across the full width below the 3D views, so titles fit.
        everything = rrb.TimeRangeBoundary.infinite()
        whole_flight = rrb.TimeAxis(view_range=rrb.TimeRange(start=everything, end=everything))
        legend = rrb.PlotLegend(corner=rrb.components.Corner2D.LeftTop)
        columns = [
            rrb.Vertical(
                *[
                    rrb.TimeSeriesView(
                        name=p.title, origin=f"/plots/{p.key}", axis_x=whole_flight, plot_legend=legend
                    )
                    for p in col
                ]
            )
            for col in self._layout.columns
        ]
        # The main view follows the aircraft (on the whole field it is a few pixels wide);
        # the overview beside it shows the field and the paths.
        follow = rrb.Spatial3DView(
            name="Pogo",
            origin="/world",
            eye_controls=rrb.EyeControls3D(tracking_entity="/world/vehicle"),
            line_grid=rrb.LineGrid3D(visible=True, spacing=1.0),
        )
        overview = rrb.Spatial3DView(
            name="Overview", origin="/world", line_grid=rrb.LineGrid3D(visible=True, spacing=5.0)
        )
        return rrb.Blueprint(
            rrb.Vertical(
                rrb.Horizontal(follow, overview, column_shares=[3, 2]),
                rrb.Horizontal(*columns),
                row_shares=[2, 3],
            ),
            rrb.TimePanel(timeline="sim_time"),
            collapse_panels=False,
        )

    def _log_scene(self, commanded: NDArray[np.float64] | None) -> None:
        rr, rec, m = self._rr, self._rec, self._model
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(
            "world/ground",
            rr.Boxes3D(
                half_sizes=[[200.0, 200.0, 0.005]],
                centers=[[0.0, 0.0, -0.005]],
                colors=[[86, 112, 80]],
                fill_mode="solid",
            ),
            static=True,
        )
        for body in range(1, m.nbody):  # poses are temporal, sent with the rows
            self._log_body_geoms(body)
        rec.log(
            "world/vehicle/forces/thrust",
            rr.Arrows3D.from_fields(colors=[[230, 60, 40]], radii=[0.006]),
            static=True,
        )
        rec.log(
            "world/vehicle/forces/surfaces",
            rr.Arrows3D.from_fields(colors=[[40, 120, 230]], radii=[0.004]),
            static=True,
        )
        if commanded is not None and len(commanded) > 1:
            rec.log(
                "world/path/commanded",
                rr.LineStrips3D([commanded], colors=[[0, 200, 220]], radii=[0.02]),
                static=True,
            )
        for panel in self._layout.panels:
            rec.log(
                f"plots/{panel.key}",
                rr.SeriesLines(names=[f"{s.label} ({panel.unit})" for s in panel.series]),
                static=True,
            )

    def _entity(self, body: int) -> str:
        name = mujoco.mj_id2name(self._model, mujoco.mjtObj.mjOBJ_BODY, body)
        return "world/vehicle" if name == "airframe" else f"world/vehicle/{name}"

    def _log_body_geoms(self, body: int) -> None:
        rr, rec, m = self._rr, self._rec, self._model
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != body:
                continue
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
            rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
            color = [int(255 * c) for c in rgba]
            pos, q, size = m.geom_pos[g], m.geom_quat[g], m.geom_size[g]
            kind = m.geom_type[g]
            entity = f"{self._entity(body)}/geoms/{name}"
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                shape = rr.Boxes3D(
                    half_sizes=[size],
                    centers=[pos],
                    quaternions=[_xyzw(q)],
                    colors=[color],
                    fill_mode="solid",
                )
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                # Rerun's capsule runs from its translation along local +z.
                start = pos - _rotate(q, np.array([0.0, 0.0, size[1]]))
                shape = rr.Capsules3D(
                    lengths=[2 * size[1]],
                    radii=[size[0]],
                    translations=[start],
                    quaternions=[_xyzw(q)],
                    colors=[color],
                )
            elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
                shape = rr.Cylinders3D(
                    lengths=[2 * size[1]],
                    radii=[size[0]],
                    centers=[pos],
                    quaternions=[_xyzw(q)],
                    colors=[color],
                )
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                shape = rr.Ellipsoids3D(
                    half_sizes=[[size[0]] * 3], centers=[pos], colors=[color], fill_mode="solid"
                )
            elif kind == mujoco.mjtGeom.mjGEOM_MESH:
                mesh = m.geom_dataid[g]
                v0, nv = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
                f0, nf = m.mesh_faceadr[mesh], m.mesh_facenum[mesh]
                vertices = _rotate(q, m.mesh_vert[v0 : v0 + nv]) + pos
                shape = rr.Mesh3D(
                    vertex_positions=vertices,
                    triangle_indices=m.mesh_face[f0 : f0 + nf],
                    albedo_factor=color,
                )
            else:
                continue
            rec.log(entity, shape, static=True)

    # --- rows -------------------------------------------------------------------------

    def send(self, columns: Mapping[str, NDArray[np.float64]]) -> None:
        """Send a block of log rows (``columns[name]`` arrays of equal length), then flush.

        A file that can no longer be written (the file-writer thread stops on a full disk and
        the flush raises) ends the recording, not the flight: later blocks are dropped and
        :meth:`close` reports it."""
        if self.failure is not None:
            return
        try:
            self._send(columns)
        except RuntimeError as error:
            self.failure = str(error)

    def _send(self, columns: Mapping[str, NDArray[np.float64]]) -> None:
        rr, rec, m = self._rr, self._rec, self._model
        time = columns["time_s"]
        if len(time) == 0:
            return
        index = [rr.TimeColumn("sim_time", duration=_time_ns(time))]
        enu = np.c_[columns["east_m"], columns["north_m"], columns["altitude_m"]]
        eta = np.c_[[columns[f"attitude_eta{i}"] for i in range(1, 5)]].T
        q_wxyz = np.array([quat.to_mujoco(e) for e in eta])
        rec.send_columns(
            "world/vehicle",
            indexes=index,
            columns=rr.Transform3D.columns(translation=enu, quaternion=_xyzw(q_wxyz)),
        )
        for name, column in (
            ("elevon_left", "elevon_left_rad"),
            ("elevon_right", "elevon_right_rad"),
            ("rudder", "rudder_rad"),
        ):
            body = m.body(name).id
            axis = m.jnt_axis[m.body_jntadr[body]]
            half = columns[column] / 2.0
            rotation = np.c_[np.outer(np.sin(half), axis), np.cos(half)]
            rec.send_columns(
                f"world/vehicle/{name}",
                indexes=index,
                columns=rr.Transform3D.columns(
                    translation=np.tile(m.body_pos[body], (len(time), 1)), quaternion=rotation
                ),
            )
        prop = m.site("propeller").pos
        thrust = np.zeros((len(time), 3))
        thrust[:, 0] = columns["thrust_n"] * THRUST_ARROW_M_PER_N
        rec.send_columns(
            "world/vehicle/forces/thrust",
            indexes=index,
            columns=rr.Arrows3D.columns(vectors=thrust, origins=np.tile(prop, (len(time), 1))),
        )
        loads = [(p, cols) for p, cols in self._loads if all(c is None or c in columns for c in cols)]
        if loads:
            vectors = np.zeros((len(time), len(loads), 3))
            origins = np.zeros_like(vectors)
            for i, (point, cols) in enumerate(loads):
                for axis, force in enumerate(cols):
                    if force is not None:
                        vectors[:, i, axis] = columns[force] * SURFACE_ARROW_M_PER_N
                origins[:, i] = point
            rec.send_columns(
                "world/vehicle/forces/surfaces",
                indexes=index,
                columns=rr.Arrows3D.columns(vectors=vectors, origins=origins),
            )
        for panel in self._layout.panels:
            present = [s for s in panel.series if s.column in columns]
            if len(present) != len(panel.series):
                continue
            values = np.c_[[columns[s.column] * s.scale for s in panel.series]].T
            rec.send_columns(f"plots/{panel.key}", indexes=index, columns=rr.Scalars.columns(scalars=values))
        self._send_trail(time, enu)
        rec.flush()

    def _send_trail(self, time: NDArray[np.float64], enu: NDArray[np.float64]) -> None:
        """The path flown so far, re-sent every TRAIL_INTERVAL_S (latest-at shows it growing)."""
        rr = self._rr
        times, strips = [], []
        for t, p in zip(time, enu, strict=True):
            if t + 1e-9 < self._next_trail_s:
                continue
            self._trail.append(p)
            if len(self._trail) > TRAIL_MAX_POINTS:
                self._trail = self._trail[::2]  # keep the whole path, at half the density
            times.append(t)
            strips.append(np.array(self._trail))
            self._next_trail_s = t + TRAIL_INTERVAL_S
        if strips:
            self._rec.send_columns(
                "world/path/actual",
                indexes=[rr.TimeColumn("sim_time", duration=_time_ns(np.array(times)))],
                columns=rr.LineStrips3D.columns(
                    strips=strips, colors=np.tile([[230, 80, 200]], (len(strips), 1))
                ),
            )

    def close(self) -> None:
        """Flush and finish the file (writes its footer); :class:`OutputError` if it could not
        be written whole."""
        if self.failure is None:
            try:
                self._rec.flush()
            except RuntimeError as error:
                self.failure = str(error)
        self._rec.disconnect()
        if self.failure is not None:
            raise OutputError(self.failure)
