"""Full-envelope aerodynamics: the wing and fins as spanwise segments. Pure functions.

The model (after Khan & Nahon, "Real-time modeling of agile fixed-wing UAV aerodynamics",
ICUAS 2015, the model of PX4's built-in tailsitter simulator): each lifting surface is cut
into spanwise strips; each strip sees its own airflow and produces lift, drag and a
quarter-chord moment from the section curves (:mod:`tailsitter.aero.sections`) at its own
angle of attack. Body axes (x nose, y right, z belly), SI units.

For a strip with quarter-chord point r (at its mid-span) and span axis s:

- Airflow relative to the strip: ``a = wind - (v + omega x r)``, plus, for strips inside the
  propeller slipstream, ``-dV x`` with the momentum-theory far-wake increment
  ``dV = sqrt(Va^2 + 2 T / (rho Ap)) - Va`` (``Va`` = the axial inflow into the propeller,
  >= 0). At zero airspeed ``dV`` is the paper's Eq. 3 slipstream speed. Moving through the air
  makes the strips damp rotation by themselves: no separate damping derivatives.
- Only the components in the section plane count (strip theory): ``a_c`` along the chord (x)
  and ``a_n`` along the normal ``n = x X s``; ``V^2 = a_c^2 + a_n^2``,
  ``alpha = atan2(-a_n, -a_c)`` (positive when the air meets the side opposite n).
- Force ``1/2 rho V^2 S (CL Lhat + CD ahat)`` at r, with ``ahat = (a_c x + a_n n) / V`` the
  drag direction and ``Lhat = ahat x s = (-a_n x + a_c n) / V``; moment
  ``1/2 rho V^2 S c Cm s`` about r.
- Jet momentum: a strip inside the slipstream is a long chord c in a jet only ``h`` thick
  (``h = 2 sqrt((ds/2)^2 - s^2)`` at its station). A crossflow w at angle ``w / Vs`` cannot
  produce more normal force than turning the jet slab the strip cuts, ``rho Vs (h ds) w``,
  where strip theory would give ``1/2 rho Vs^2 (c ds) 2 pi w / Vs``: ``h / (pi c)`` of it (0.06
  for the Pogo's inner wing, 0.27 for the fins). So the section lift and moment at alpha of a
  slipstream strip count the slipstream's excess dynamic pressure at ``min(1, h / (pi c))``
  and the freestream's in full: ``(V0^2 + k (V^2 - V0^2)) / V^2`` with V0 the speed without
  the slipstream. Without it, strip theory makes the Pogo's inner wing push 4 N per m/s of
  belly-first drift, more than its weight at 1 m/s. The flap increments below are NOT
  limited: they are the paper's hover model (Eqs. 7-19), which this model must reproduce at
  zero airspeed; the paper's strips in the jet never see a crossflow, so this limit is where
  the two differ in motion, and the paper's flap forces are themselves far above the jet's
  momentum (Eq. 13 gives 23 N/rad against ``T eps`` ~ 2 N/rad).
- Wing strips have ``s = +y`` (n = +z), fin strips ``s = -z`` (n = +y), so that at zero
  airspeed the strip force and moment signs are the hover model's: a positive deflection
  (elevon trailing edge toward +z, rudder toward +y, i.e. toward +n) gives a force along -n.
- A control surface on a strip adds, with ``de = eps delta`` (Eq. 9's flap effectiveness for
  the strip's chord) and Beard & McLain's separation weight sigma(alpha) (2012, Eq. 4.10,
  stall at ``FLAP_STALL_RAD``): ``dCL = de cos^2(alpha) ((1 - sigma) CLa + 2 sigma)``,
  ``dCD = 2 sigma de sin(alpha) cos(alpha)`` and
  ``dCm = Cm_d delta cos^2(alpha) ((1 - sigma) + 2 sigma / CLa)`` (Eq. 15). Attached, this is the
  paper's thin-airfoil strip theory (Eqs. 7, 13-14, 16, 19); separated, it is the change of a
  flat plate's normal force ``CN = 2 sin alpha`` when its angle grows by de
  (``dCN = 2 cos(alpha) de``, resolved into lift and drag). Near 180 deg (flow from the
  trailing edge) the same form is kept although the flap then leads: a known simplification.
  On a slipstream strip this holds for the freestream's share of the dynamic pressure,
  ``V0^2 / V^2``; the slipstream's excess flows along the surface and keeps the paper's
  increments ``CLa de`` and ``Cm_d delta`` at any alpha. At zero airspeed the share is nil and
  the strip is exactly the paper's.

Left out: the fuselage (the Pogo's is a profile of crossed sheets), propeller coefficients'
dependence on advance ratio (the data are static; Eqs. 1-2 are used at every speed), and
downwash and the vortex ring state.

Strips are cut so that none straddles the slipstream edge or a control-surface edge: at zero
airspeed each slipstream strip is exactly a strip of the paper's hover model, and the two
models agree (``tests/test_aero_segments.py``) but for the strips' profile drag and the
rudder's span (the paper counts the full slipstream height).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence

from tailsitter.aero.hover import flap_effectiveness, flap_moment_slope, slipstream_diameter
from tailsitter.aero.sections import SectionCurves, beard_sigma
from tailsitter.params import ControlSurface, Planform, VehicleParams

FLAP_STALL_RAD = math.radians(12.0)  # the NACA 0012's stall at Re 3.6e5 (sections.py)
FLAP_BLEND_PER_RAD = 50.0  # Beard & McLain's M
OUTER_STRIPS = 2  # strips between the slipstream edge and the control surface's outer edge

NO_SURFACE, ELEVON_LEFT, ELEVON_RIGHT, RUDDER = -1, 0, 1, 2


@dataclasses.dataclass(frozen=True)
class Segment:
    """One spanwise segment (strip) of a lifting surface."""

    name: str
    point: tuple[float, float, float]  # quarter chord at mid-span, body frame, m
    span_axis: tuple[float, float, float]  # +y for the wing, -z for the fins
    area_m2: float
    chord_m: float
    in_slipstream: bool
    surface: int  # NO_SURFACE, ELEVON_LEFT, ELEVON_RIGHT or RUDDER
    flap_effectiveness: float  # Eq. 9 for the surface's chord over the strip's
    flap_moment_slope: float  # Eq. 15, 1/rad
    jet_factor: float = 1.0  # h / (pi c) <= 1 inside the slipstream (see the module docstring)

    @property
    def normal(self) -> tuple[float, float, float]:
        """n = x X s: +z for the wing, +y for the fins."""
        _, sy, sz = self.span_axis
        return (0.0, -sz, sy)


def _cuts(planform: Planform, surface: ControlSurface, ds: float) -> list[float]:
    """Spanwise stations (from the axis to the tip) that no strip crosses."""
    edge = min(ds / 2.0, planform.semispan_m)
    stations = {0.0, surface.inner_m, surface.outer_m, edge, planform.semispan_m}
    if surface.outer_m > edge:
        for k in range(1, OUTER_STRIPS):
            stations.add(edge + (surface.outer_m - edge) * k / OUTER_STRIPS)
    return sorted(s for s in stations if s <= planform.semispan_m)


def _surface_segments(
    prefix: str,
    planform: Planform,
    surface: ControlSurface,
    ds: float,
    span_index: int,
    sides: tuple[tuple[str, float, int], ...],
    span_axis: tuple[float, float, float],
) -> list[Segment]:
    strips = []
    cuts = _cuts(planform, surface, ds)
    for side, sign, surface_id in sides:
        for i, (s0, s1) in enumerate(itertools.pairwise(cuts)):
            mid = 0.5 * (s0 + s1)
            chord = planform.chord_m(mid)
            point = [planform.leading_edge_x_m(mid) - 0.25 * chord, 0.0, 0.0]
            point[span_index] = sign * mid
            has_surface = surface.inner_m <= s0 and s1 <= surface.outer_m
            inside = s1 <= ds / 2.0 + 1e-12
            jet = 2.0 * math.sqrt(max((ds / 2.0) ** 2 - mid * mid, 0.0))  # jet thickness at mid
            strips.append(
                Segment(
                    name=f"{prefix}_{side}_{i}",
                    point=(point[0], point[1], point[2]),
                    span_axis=span_axis,
                    area_m2=(s1 - s0) * chord,
                    chord_m=chord,
                    in_slipstream=inside,
                    surface=surface_id if has_surface else NO_SURFACE,
                    flap_effectiveness=flap_effectiveness(surface.chord_m, chord) if has_surface else 0.0,
                    flap_moment_slope=flap_moment_slope(surface.chord_m, chord) if has_surface else 0.0,
                    jet_factor=min(1.0, jet / (math.pi * chord)) if inside else 1.0,
                )
            )
    return strips


def vehicle_segments(params: VehicleParams) -> tuple[Segment, ...]:
    """The Pogo's wing (both sides) and fins (dorsal and ventral) as strips."""
    ds = slipstream_diameter(params.propeller.diameter_m)
    wing = _surface_segments(
        "wing", params.wing, params.elevons, ds, 1,
        (("right", 1.0, ELEVON_RIGHT), ("left", -1.0, ELEVON_LEFT)), (0.0, 1.0, 0.0),
    )  # fmt: skip
    fins = _surface_segments(
        "fin", params.tail, params.rudder, ds, 2,
        (("ventral", 1.0, RUDDER), ("dorsal", -1.0, RUDDER)), (0.0, 0.0, -1.0),
    )  # fmt: skip
    return tuple(wing + fins)


@dataclasses.dataclass(frozen=True)
class SegmentModel:
    """Everything the strip evaluation needs, resolved once per vehicle."""

    segments: tuple[Segment, ...]
    section: SectionCurves
    rho: float
    lift_slope: float  # CLa for the flap increments, Eq. 8
    disc_area_m2: float

    @classmethod
    def from_vehicle(cls, params: VehicleParams, section: SectionCurves) -> SegmentModel:
        return cls(
            segments=vehicle_segments(params),
            section=section,
            rho=params.environment.air_density_kg_m3,
            lift_slope=params.aero.section_lift_slope_per_rad,
            disc_area_m2=params.propeller.disc_area_m2,
        )


def slipstream_increment(thrust_n: float, axial_inflow_m_s: float, rho: float, disc_area_m2: float) -> float:
    """Far-wake slipstream speed minus the inflow, momentum theory, m/s.

    ``dV = sqrt(Va^2 + 2 T / (rho Ap)) - Va``; at ``Va = 0`` it is Eq. 3. A negative inflow
    (flying tail first into the propeller) is taken as zero: the vortex ring state is not
    modelled.
    """
    va = axial_inflow_m_s if axial_inflow_m_s > 0.0 else 0.0
    t = thrust_n if thrust_n > 0.0 else 0.0
    return math.sqrt(va * va + 2.0 * t / (rho * disc_area_m2)) - va


def segment_wrench(
    model: SegmentModel,
    velocity: Sequence[float],
    rates: Sequence[float],
    wind: Sequence[float],
    thrust_n: float,
    deflections: Sequence[float],
    forces_out: list[float] | None = None,
) -> tuple[float, float, float, float, float, float]:
    """Summed strip loads: body force and moment about the CM, N and N m.

    ``velocity`` (u, v, w) of the CM and ``wind`` in body axes, m/s; ``rates`` (p, q, r),
    rad/s; ``deflections`` (left elevon, right elevon, rudder), rad. With ``forces_out`` each
    strip's force (3 floats) is appended, for display. Plain floats: this runs inside the
    MuJoCo callback.
    """
    u, v, w = velocity
    p, q, r = rates
    wx, wy, wz = wind
    rho, cla = model.rho, model.lift_slope
    dv = slipstream_increment(thrust_n, u - wx, rho, model.disc_area_m2)
    section = model.section
    fx = fy = fz = mx = my = mz = 0.0
    for strip in model.segments:
        x, y, z = strip.point
        ax = wx - (u + q * z - r * y)
        ay = wy - (v + r * x - p * z)
        az = wz - (w + p * y - q * x)
        sx, sy, sz = strip.span_axis
        nz, ny = sy, -sz  # n = x X s = (0, -sz, sy)
        an = ay * ny + az * nz
        free2 = ax * ax + an * an  # the section-plane speed squared without the slipstream
        if strip.in_slipstream:
            ax -= dv
        v2 = ax * ax + an * an
        if v2 < 1e-12:
            if forces_out is not None:
                forces_out.extend((0.0, 0.0, 0.0))
            continue
        alpha = math.atan2(-an, -ax)
        cl, cd, cm = section.coefficients(alpha)
        if strip.jet_factor < 1.0:
            # The slipstream's excess dynamic pressure lifts with the jet-momentum slope.
            scale = (free2 + strip.jet_factor * (v2 - free2)) / v2
            cl *= scale
            cm *= scale
        if strip.surface != NO_SURFACE:
            delta = deflections[strip.surface]
            if delta != 0.0:
                # The freestream's share of the dynamic pressure works like a flap on a wing at
                # alpha (fading past stall); the slipstream's excess flows along the surface and
                # keeps the paper's thin-airfoil increments (Eqs. 9, 15): exactly the hover
                # model at zero airspeed.
                jet = (v2 - free2) / v2 if strip.in_slipstream else 0.0
                c = math.cos(alpha)
                s = math.sin(alpha)
                rr = alpha - math.pi * round(alpha / math.pi)  # from the nearer of 0 and 180 deg
                attached = 1.0 - beard_sigma(rr, FLAP_STALL_RAD, FLAP_BLEND_PER_RAD)
                de = strip.flap_effectiveness * delta
                dm = strip.flap_moment_slope * delta
                free = 1.0 - jet
                cl += jet * cla * de + free * de * c * c * (attached * cla + 2.0 * (1.0 - attached))
                cd += free * 2.0 * (1.0 - attached) * de * s * c
                cm += jet * dm + free * dm * c * c * (attached + 2.0 * (1.0 - attached) / cla)
        speed = math.sqrt(v2)
        qs = 0.5 * rho * v2 * strip.area_m2
        lift, drag = qs * cl / speed, qs * cd / speed
        # F = L (-an x + ax n) + D (ax x + an n), with n = (0, ny, nz).
        f_x = -lift * an + drag * ax
        f_n = lift * ax + drag * an
        f_y, f_z = f_n * ny, f_n * nz
        moment = qs * strip.chord_m * cm
        fx += f_x
        fy += f_y
        fz += f_z
        mx += y * f_z - z * f_y + moment * sx
        my += z * f_x - x * f_z + moment * sy
        mz += x * f_y - y * f_x + moment * sz
        if forces_out is not None:
            forces_out.extend((f_x, f_y, f_z))
    return fx, fy, fz, mx, my, mz


def control_moments(
    model: SegmentModel,
    velocity: Sequence[float],
    wind: Sequence[float],
    thrust_n: float,
    deflections: Sequence[float],
    step_rad: float = 0.01,
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """The aerodynamic moment at ``deflections``, each control's moment slope, the elevator's force.

    Returns ``((Mx, My, Mz), (dMx/d da, dMy/d de, dMz/d dr), dF/d de)``: the moment (N m) of
    :func:`segment_wrench` at zero body rates with the surfaces at ``deflections`` (left
    elevon, right elevon, rudder, rad), and the slopes (N m/rad) of the aileron about x, the
    elevator about y and the rudder about z, and the body force per radian of elevator
    (N/rad: the paper's elevator is as much a force as a moment, Eq. 13), with
    ``delta_e = (r + l) / 2`` and
    ``delta_a = (r - l) / 2`` (:func:`tailsitter.aero.hover.elevons_from_aileron_elevator`).
    Every strip's load is affine in its surface's deflection (the flap increments above are
    linear in it at any alpha), so one step per control gives the slope exactly. At zero
    airspeed the aileron's and elevator's slopes are the hover model's
    (:func:`tailsitter.control.attitude.control_effectiveness`; the rudder's is 4% smaller, the
    rudder counted where it is rather than over Eq. 16's full jet height); in the 10 m/s
    cruise of the Fig. 7 path the freestream over the outer elevons makes them 5-8 times larger.
    """
    left, right, rudder = deflections
    zero = (0.0, 0.0, 0.0)
    h = step_rad
    base = segment_wrench(model, velocity, zero, wind, thrust_n, (left, right, rudder))
    aileron = segment_wrench(model, velocity, zero, wind, thrust_n, (left - h, right + h, rudder))[3]
    elevator = segment_wrench(model, velocity, zero, wind, thrust_n, (left + h, right + h, rudder))
    rudder_m = segment_wrench(model, velocity, zero, wind, thrust_n, (left, right, rudder + h))[5]
    mx, my, mz = base[3], base[4], base[5]
    slopes = ((aileron - mx) / h, (elevator[4] - my) / h, (rudder_m - mz) / h)
    force = ((elevator[0] - base[0]) / h, (elevator[1] - base[1]) / h, (elevator[2] - base[2]) / h)
    return (mx, my, mz), slopes, force
