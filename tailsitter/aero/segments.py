"""Full-envelope aerodynamics: the wing and fins as spanwise segments. Pure functions.

The model (after Khan & Nahon, "Real-time modeling of agile fixed-wing UAV aerodynamics",
ICUAS 2015, the model of PX4's built-in tailsitter simulator): each lifting surface is cut
into spanwise strips; each strip sees its own airflow and produces lift, drag and a
quarter-chord moment from the section curves (:mod:`tailsitter.aero.sections`) at its own
angle of attack. Body axes (x nose, y right, z belly), SI units.

For a strip with quarter-chord point r (at its mid-span) and span axis s:

- Airflow relative to the strip: ``a = wind - (v + omega x r)``, plus, for strips inside the
  propeller jet (:mod:`tailsitter.aero.slipstream`), the momentum-theory far-wake increment
  ``-dV x`` (``dV = sqrt(Va^2 + 2 T / (rho Ap)) - Va``, the axial inflow ``Va`` included; Eq. 3
  at rest) and the jet's swirl ``Omega x X r`` (solid-body, carrying the propeller torque's
  angular momentum). Moving through the air makes the strips damp rotation by themselves: no
  separate damping derivatives.
- Only the components in the section plane count (strip theory): ``a_c`` along the chord (x)
  and ``a_n`` along the normal ``n = x X s``; ``V^2 = a_c^2 + a_n^2``,
  ``alpha = atan2(-a_n, -a_c)`` (positive when the air meets the side opposite n).
- Force ``1/2 rho V^2 S (CL Lhat + CD ahat)`` at r, with ``ahat = (a_c x + a_n n) / V`` the
  drag direction and ``Lhat = ahat x s = (-a_n x + a_c n) / V``; moment
  ``1/2 rho V^2 S c Cm s`` about r.
- Wing strips have ``s = +y`` (n = +z), fin strips ``s = -z`` (n = +y), so that at zero
  airspeed the strip force and moment signs are the hover model's: a positive deflection
  (elevon trailing edge toward +z, rudder toward +y, i.e. toward +n) gives a force along -n.

The jet's share. A strip inside the jet is a chord c in a jet only ``h`` thick across it
(``h`` the mean thickness of its slab, :func:`tailsitter.aero.slipstream.slab_area`). Of the
dynamic pressure ``1/2 rho V^2`` it sees, the freestream's ``1/2 rho V0^2`` (V0 the speed
without the jet) works as on any strip; the jet's excess, a share ``e = (V^2 - V0^2) / V^2``,
comes from a slab whose momentum bounds what it can do (the momentum theorem: a surface
cannot push a stream harder than the stream's change of momentum):

- Angle of attack. The slab's axial mass flux ``rho (V cos alpha) h ds`` turned through its
  crossflow ``V sin alpha`` bounds the normal force: in coefficient form
  ``|CN| <= 2 pi k |sin alpha cos alpha|``, ``k = h / (pi c)`` (0.03-0.06 for the Pogo's inner
  wing, 0.17-0.27 for its fins). On the jet's share the section pressure's normal force (and
  its moment) is scaled down by ``r = bound / |CN|`` to meet the bound, and its chordwise part
  by ``r^2``: where the bound is loose the section's force keeps its direction, where it binds
  the jet pushes the plate along its normal (a thin jet turned by a plate: no leading-edge
  suction, so straightening the swirl gives back no thrust it has no energy for). The
  friction, ``CD(0)`` along the flow, is left alone. At small alpha this is
  strip theory times ``k``; a stalled section no longer sets it (a long plate turns a thin jet
  whatever the section does), and a thin jet meeting a plate broadside pushes it no harder
  than its momentum. It is what straightens the swirl: the wing and fins in the jet are a
  stator of high solidity and take back most of the propeller's torque.
- Control surfaces (elevons, rudder): the flap-chord strip inside the jet, the idea of
  PX4's simulator (``simulator_sih``, after Chiappinelli, McGill M.Eng. thesis 2018: the part
  of the chord in the slipstream is its own segment, a full flap). The surface, chord
  ``c_f``, is a plate at incidence ``delta`` to the jet's flow; thin-airfoil theory gives it
  ``CLa c_f delta`` of lift per unit span and dynamic pressure, and turning its slab (axial mass
  flux ``rho V cos(alpha) h``) by no more than delta bounds that by ``2 h cos(alpha) delta``: the
  jet's share adds the lift coefficient (on the strip's area)
  ``e delta min(CLa c_f, 2 h |cos alpha|) / c`` along Lhat at the surface's own quarter chord
  ``x_te + 3 c_f / 4``. Summed over the strips of an elevon pair this is at most
  ``T delta`` (all of the jet turned by delta) and acts 0.3 m behind the CM: where the
  paper's Eqs. 13-14 put 20 N/rad of force at the wing's quarter chord (ahead of the CM) and
  let a 2 N m/rad flap moment of the whole chord's circulation do the pitching, the jet can
  only be turned at the flap. Linear in delta: small-angle turning (``sin delta ~ delta``,
  6% high at 35 deg), no flap stall in the jet.
- The freestream's share of a control surface, and every surface outside the jet, works like
  a flap on a wing at alpha, with ``de = eps delta`` (Eq. 9's flap effectiveness for the strip's
  chord) and Beard & McLain's separation weight sigma(alpha) (2012, Eq. 4.10, stall at
  ``FLAP_STALL_RAD``): ``dCL = de cos^2(alpha) ((1 - sigma) CLa + 2 sigma)``,
  ``dCD = 2 sigma de sin(alpha) cos(alpha)`` and
  ``dCm = Cm_d delta cos^2(alpha) ((1 - sigma) + 2 sigma / CLa)`` (Eq. 15). Attached, this is the
  paper's thin-airfoil strip theory (Eqs. 7, 13-14, 16, 19); separated, it is the change of a
  flat plate's normal force ``CN = 2 sin alpha`` when its angle grows by de
  (``dCN = 2 cos(alpha) de``, resolved into lift and drag). Near 180 deg (flow from the
  trailing edge) the same form is kept although the flap then leads: a known simplification.

At zero airspeed the model therefore no longer reduces to the paper's Sec. II: its control
derivatives are those the jet's momentum allows (``tests/test_aero_segments.py`` and the
README give the ratios), and the swirl takes back the propeller torque that the paper leaves
to the ailerons. Every load stays affine in each deflection (what the trim solvers rely on).

Left out: the fuselage (the Pogo's is a profile of crossed sheets), the propeller's own
normal force at incidence, the propeller coefficients' dependence on advance ratio (the data
are static; Eqs. 1-2 are used at every speed), the wake's widening with speed and by mixing,
downwash and the vortex ring state.

Strips are cut so that none straddles the jet's edge or a control-surface edge.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from typing import Protocol

from tailsitter.aero.hover import flap_effectiveness, flap_moment_slope, slipstream_diameter
from tailsitter.aero.sections import SectionCurves, beard_sigma
from tailsitter.aero.slipstream import slab_area, slipstream_increment, swirl_rate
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
    jet_thickness_m: float = 0.0  # mean thickness of the jet across the strip (0 outside it)
    flap_chord_m: float = 0.0  # the control surface's chord (0 without one)
    flap_x_m: float = 0.0  # body x of the control surface's quarter chord, m

    @property
    def normal(self) -> tuple[float, float, float]:
        """n = x X s: +z for the wing, +y for the fins."""
        _, sy, sz = self.span_axis
        return (0.0, -sz, sy)

    @property
    def jet_factor(self) -> float:
        """``k = h / (pi c)``, at most 1: the jet's momentum over strip theory's lift slope."""
        return min(1.0, self.jet_thickness_m / (math.pi * self.chord_m))

    @property
    def station_m(self) -> float:
        """Distance of the strip's middle from the body axis, m."""
        return abs(self.point[1]) + abs(self.point[2])

    @property
    def span_m(self) -> float:
        """The strip's width along its span axis, m (area over mid chord: exact for a taper)."""
        return self.area_m2 / self.chord_m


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
                    jet_thickness_m=slab_area(s0, s1, ds / 2.0) / (s1 - s0) if inside else 0.0,
                    flap_chord_m=surface.chord_m if has_surface else 0.0,
                    flap_x_m=planform.trailing_edge_x_m + 0.75 * surface.chord_m if has_surface else 0.0,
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


Wrench = tuple[float, float, float, float, float, float]


class WrenchKernel(Protocol):
    """A compiled :func:`segment_wrench` of one model (tailsitter.aero.native_strips.NativeStrips)."""

    def __call__(
        self, velocity: Sequence[float], rates: Sequence[float], wind: Sequence[float], thrust_n: float,
        deflections: Sequence[float],
    ) -> Wrench: ...  # fmt: skip

    def with_forces(
        self, velocity: Sequence[float], rates: Sequence[float], wind: Sequence[float], thrust_n: float,
        deflections: Sequence[float],
    ) -> tuple[Wrench, list[float]]: ...  # fmt: skip


@dataclasses.dataclass(frozen=True)
class SegmentModel:
    """Everything the strip evaluation needs, resolved once per vehicle."""

    segments: tuple[Segment, ...]
    section: SectionCurves
    rho: float
    lift_slope: float  # CLa for the flap increments, Eq. 8
    disc_area_m2: float
    zero_lift_drag: float = 0.0  # the section's CD(0): friction, which the jet's bound leaves alone
    torque_per_thrust_m: float = 0.0  # Mp / Tp from Eqs. 1-2: C_lp dp / C_T, m
    spin_direction: int = 1  # the propeller's (and its swirl's) sense about +x
    slab_second_moment_m4: float = 1.0  # sum(h ds s^2) over the strips in the jet (swirl_rate)
    # Each strip's numbers as one plain tuple, in the order segment_wrench unpacks them (attribute
    # lookups on 20 dataclasses per call cost a fifth of the evaluation); derived, not given.
    rows: tuple[tuple[float, ...], ...] = dataclasses.field(init=False, repr=False, compare=False)
    # A compiled segment_wrench of this very model, bit-identical to it (None: the Python below
    # runs; tailsitter.aero.native_strips.accelerated sets it).
    kernel: WrenchKernel | None = dataclasses.field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rows = []
        for s in self.segments:
            (x, y, z), (sx, sy, sz) = s.point, s.span_axis
            rows.append(
                (
                    *(x, y, z, sx, sy, sz, sy, -sz),  # the point, the span axis and the normal's y, z
                    *(float(s.in_slipstream), float(s.surface), s.area_m2, s.chord_m),
                    *(s.flap_effectiveness, s.flap_moment_slope, s.jet_factor, s.jet_thickness_m),
                    *(s.flap_chord_m, s.flap_x_m, y * sy + z * sz),  # the last: the swirl's arm
                )
            )
        object.__setattr__(self, "rows", tuple(rows))

    @classmethod
    def from_vehicle(cls, params: VehicleParams, section: SectionCurves) -> SegmentModel:
        segments = vehicle_segments(params)
        prop = params.propeller
        return cls(
            segments=segments,
            section=section,
            rho=params.environment.air_density_kg_m3,
            lift_slope=params.aero.section_lift_slope_per_rad,
            disc_area_m2=prop.disc_area_m2,
            zero_lift_drag=section.cd(0.0),
            torque_per_thrust_m=prop.torque_coefficient * prop.diameter_m / prop.thrust_coefficient,
            spin_direction=prop.spin_direction,
            slab_second_moment_m4=sum(
                s.jet_thickness_m * s.span_m * s.station_m**2 for s in segments if s.in_slipstream
            ),
        )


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
    strip's force (3 floats, its control surface's included) is appended, for display. Plain
    floats: this runs inside the MuJoCo callback.
    """
    if model.kernel is not None:
        if forces_out is None:
            return model.kernel(velocity, rates, wind, thrust_n, deflections)
        wrench, forces = model.kernel.with_forces(velocity, rates, wind, thrust_n, deflections)
        forces_out.extend(forces)
        return wrench
    u, v, w = velocity
    p, q, r = rates
    wx, wy, wz = wind
    rho, cla, cd0 = model.rho, model.lift_slope, model.zero_lift_drag
    inflow = u - wx
    dv = slipstream_increment(thrust_n, inflow, rho, model.disc_area_m2)
    jet_speed = (inflow if inflow > 0.0 else 0.0) + dv
    torque = model.torque_per_thrust_m * thrust_n
    swirl = swirl_rate(torque, jet_speed, rho, model.slab_second_moment_m4, model.spin_direction)
    coefficients = model.section.coefficients_at
    two_pi, half_rho = 2.0 * math.pi, 0.5 * rho
    fx = fy = fz = mx = my = mz = 0.0
    for x, y, z, sx, sy, sz, nz, ny, inside, surface, area, chord, eps, cmd, k, h, cf, xf, arm in model.rows:
        ax = wx - (u + q * z - r * y)
        ay = wy - (v + r * x - p * z)
        az = wz - (w + p * y - q * x)
        an = ay * ny + az * nz  # n = x X s = (0, -sz, sy)
        free2 = ax * ax + an * an  # the section-plane speed squared without the jet
        if inside:
            ax -= dv
            an += swirl * arm  # the swirl (0, -Omega z, Omega y) along n: Omega (y sy + z sz)
        v2 = ax * ax + an * an
        if v2 < 1e-12:
            if forces_out is not None:
                forces_out.extend((0.0, 0.0, 0.0))
            continue
        speed = math.sqrt(v2)
        ca, sa = -ax / speed, -an / speed  # cos and sin of alpha
        alpha = math.atan2(-an, -ax)
        cl, cd, cm = coefficients(alpha, ca, sa)
        # The jet's share, e; none where the jet slows the flow (tail first through one's own
        # slipstream: the vortex ring state, not modelled).
        jet = (v2 - free2) / v2 if inside and v2 > free2 else 0.0
        if jet > 0.0 and k < 1.0:
            # The jet's share of the pressure's normal force turns no more than its slab's momentum.
            cn = cl * ca + (cd - cd0) * sa
            bound = two_pi * k * abs(sa * ca)
            size = cn if cn >= 0.0 else -cn
            if size > bound:
                ratio = bound / size
                ct = (cd - cd0) * ca - cl * sa  # the pressure's chordwise part, aft positive
                cn *= 1.0 - jet * (1.0 - ratio)
                ct *= 1.0 - jet * (1.0 - ratio * ratio)  # toward the plate's normal as it binds
                cl = cn * ca - ct * sa
                cd = cd0 + cn * sa + ct * ca
                cm *= 1.0 - jet * (1.0 - ratio)
        flap = 0.0  # the jet's share of the control surface's lift coefficient
        if surface >= 0.0:
            delta = deflections[int(surface)]
            if delta != 0.0:
                free = 1.0 - jet
                if free > 0.0:
                    # The freestream's share: a flap on a wing at alpha, fading past stall.
                    rr = alpha - math.pi * round(alpha / math.pi)  # from the nearer of 0 and 180 deg
                    attached = 1.0 - beard_sigma(rr, FLAP_STALL_RAD, FLAP_BLEND_PER_RAD)
                    de = free * eps * delta
                    dm = free * cmd * delta
                    c2 = ca * ca
                    cl += de * c2 * (attached * cla + 2.0 * (1.0 - attached))
                    cd += 2.0 * (1.0 - attached) * de * sa * ca
                    cm += dm * c2 * (attached + 2.0 * (1.0 - attached) / cla)
                if jet > 0.0:
                    # The jet's share: the flap-chord strip, its lift bounded by turning its slab.
                    turned = 2.0 * h * abs(ca)  # the slab's axial mass flux
                    flap = jet * delta * min(cla * cf, turned) / chord
        qs = half_rho * v2 * area
        lift, drag = qs * cl / speed, qs * cd / speed
        # F = L (-an x + ax n) + D (ax x + an n), with n = (0, ny, nz).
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
            lift = qs * flap / speed  # along Lhat, at the surface's quarter chord
            g_x, g_n = -lift * an, lift * ax
            g_y, g_z = g_n * ny, g_n * nz
            fx += g_x
            fy += g_y
            fz += g_z
            mx += y * g_z - z * g_y
            my += z * g_x - xf * g_z
            mz += xf * g_y - y * g_x
            f_x, f_y, f_z = f_x + g_x, f_y + g_y, f_z + g_z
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
    (N/rad), with ``delta_e = (r + l) / 2`` and ``delta_a = (r - l) / 2``
    (:func:`tailsitter.aero.hover.elevons_from_aileron_elevator`). Every strip's load is affine
    in its surface's deflection, so one step per control gives the slope exactly. Hovering at
    the Pogo's weight in thrust the slopes are (-0.105, -0.70, +1.15) N m/rad, what the jet's
    momentum allows (the paper's Sec. II gives (-0.91, -1.49, +2.73)); in the 10 m/s cruise the
    freestream over the outer elevons makes them several times larger.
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
