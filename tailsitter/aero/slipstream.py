"""The propeller jet of the full-envelope model: its speed, its slabs and its swirl. Pure functions.

Momentum theory of an actuator disc of area ``Ap`` giving thrust ``T`` in an axial inflow
``Va`` (e.g. McCormick, *Aerodynamics, Aeronautics, and Flight Mechanics*, 2nd ed., 1995,
Sec. 6.2): the far-wake speed is ``Vj = sqrt(Va^2 + 2 T / (rho Ap))`` and the thrust is the
jet's excess momentum flux, ``T = rho Aw Vj (Vj - Va)``. At ``Va = 0`` this is the paper's
Eq. 3 with the far-wake area ``Aw = Ap / 2`` (diameter ``dp / sqrt(2)``). The model keeps the
jet at that static far-wake radius at every speed (with an inflow the real wake contracts less,
``Aw / Ap = (Va + v) / (Va + 2 v)``; with the radius fixed no strip ever leaves the jet).

A flat surface through the jet axis (the wing in the x-y plane, the fins in the x-z plane)
cuts it into slabs: the strip between spanwise stations ``s0`` and ``s1`` sees the jet
over the thickness ``h(s) = 2 sqrt(R^2 - s^2)`` across it, and its slab carries the mass flux
``rho Vj h ds``. :func:`slab_area` is the exact area of that slab's cross-section, so the
slabs of a surface add up to the whole jet: the jet-momentum bounds of
:mod:`tailsitter.aero.segments` hold for the sum, not only per strip.

Swirl (angular-momentum theory, Glauert in Durand's *Aerodynamic Theory*, Vol. IV, 1935,
Div. L, Ch. VII): the torque ``Mp`` that turns the propeller leaves the disc as the jet's
angular-momentum flux, ``Mp = integral(rho Vj v_theta r dA)``. The model takes the far-wake
swirl as a solid-body rotation ``Omega`` about the axis, in the propeller's sense of spin
(an assumption: the real swirl falls to zero at the axis and the edge), so that each slab of
a surface through the axis meets a uniform crossflow ``Omega s``. ``Omega`` is set on the
model's own slabs, :func:`swirl_rate`, so that straightening the whole swirl returns exactly
``Mp``: angular momentum is conserved by the discretisation, not only in its limit.
"""

from __future__ import annotations

import math


def slipstream_increment(thrust_n: float, axial_inflow_m_s: float, rho: float, disc_area_m2: float) -> float:
    """Far-wake slipstream speed minus the inflow, momentum theory, m/s.

    ``dV = sqrt(Va^2 + 2 T / (rho Ap)) - Va``; at ``Va = 0`` it is Eq. 3. A negative inflow
    (flying tail first into the propeller) is taken as zero: the vortex ring state is not
    modelled. Negative thrust is taken as zero.
    """
    va = axial_inflow_m_s if axial_inflow_m_s > 0.0 else 0.0
    t = thrust_n if thrust_n > 0.0 else 0.0
    return math.sqrt(va * va + 2.0 * t / (rho * disc_area_m2)) - va


def slab_area(s0_m: float, s1_m: float, radius_m: float) -> float:
    """Area of the jet's cross-section between the lines ``s = s0`` and ``s = s1``, m^2.

    ``integral_{s0}^{s1} 2 sqrt(R^2 - s^2) ds = [s sqrt(R^2 - s^2) + R^2 asin(s / R)]``, the
    stations clipped to ``[-R, R]`` (a slab outside the jet has no area).
    """
    r2 = radius_m * radius_m

    def primitive(s: float) -> float:
        s = min(max(s, -radius_m), radius_m)
        return s * math.sqrt(max(r2 - s * s, 0.0)) + r2 * math.asin(s / radius_m)

    return primitive(s1_m) - primitive(s0_m)


def swirl_rate(
    torque_n_m: float, jet_speed_m_s: float, rho: float, slab_second_moment_m4: float, spin_direction: int
) -> float:
    """The jet's solid-body swirl rate about the body x axis, rad/s (signed with the spin).

    ``Omega = spin Mp / (rho Vj J)``, ``J = sum(h_i ds_i s_i^2)`` over the slabs of every
    surface in the jet (m^4): a fully straightened swirl hands each slab's angular-momentum
    flux ``rho Vj (h_i ds_i) Omega s_i^2`` to its strip, and these add up to ``Mp``. (For the
    continuous jet, the wing's slabs carry half of ``rho Vj Omega pi R^4 / 2`` and the fins'
    the other half.) Zero without torque or jet speed.
    """
    if torque_n_m <= 0.0 or jet_speed_m_s <= 0.0:
        return 0.0
    return spin_direction * torque_n_m / (rho * jet_speed_m_s * slab_second_moment_m4)
