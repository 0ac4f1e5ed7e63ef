"""The propeller jet: momentum theory's speed, the slabs a surface cuts it into, the swirl."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailsitter import VehicleParams
from tailsitter.aero.slipstream import slab_area, slipstream_increment, swirl_rate


def test_slipstream_increment_is_eq_3_at_rest_and_fades_with_speed(pogo: VehicleParams) -> None:
    rho, area = pogo.environment.air_density_kg_m3, pogo.propeller.disc_area_m2
    assert slipstream_increment(3.0, 0.0, rho, area) == pytest.approx(math.sqrt(2 * 3.0 / (rho * area)))
    # Far-wake speed sqrt(Va^2 + 2T/(rho A)) minus Va: a 10 m/s inflow with the same thrust.
    v_far = math.sqrt(100 + 2 * 3.0 / (rho * area))
    assert slipstream_increment(3.0, 10.0, rho, area) == pytest.approx(v_far - 10.0)
    assert slipstream_increment(0.0, 10.0, rho, area) == 0.0
    # The thrust is the far wake's excess momentum flux, T = rho (Ap / 2 ...) at rest: with
    # Aw = Ap / 2, rho Aw Vs^2 = T.
    vs = slipstream_increment(3.0, 0.0, rho, area)
    assert rho * (area / 2) * vs**2 == pytest.approx(3.0, rel=1e-12)


def test_slab_area_is_the_circle_cut_by_lines() -> None:
    radius = 0.07
    assert slab_area(-radius, radius, radius) == pytest.approx(math.pi * radius**2, rel=1e-12)
    assert slab_area(0.0, radius, radius) == pytest.approx(math.pi * radius**2 / 2, rel=1e-12)
    assert slab_area(-1.0, 1.0, radius) == pytest.approx(math.pi * radius**2, rel=1e-12)  # clipped
    assert slab_area(0.2, 0.3, radius) == 0.0  # outside the jet
    # Against numerical quadrature of 2 sqrt(R^2 - s^2) over an inner slab.
    s = np.linspace(0.01, 0.05, 200001)
    h = 2 * np.sqrt(radius**2 - s**2)
    quad = float(np.sum((h[1:] + h[:-1]) / 2 * np.diff(s)))
    assert slab_area(0.01, 0.05, radius) == pytest.approx(quad, rel=1e-9)


def test_swirl_rate_carries_the_torque() -> None:
    """A solid-body swirl Omega in a jet of speed Vj and radius R carries the angular-momentum
    flux rho Vj Omega pi R^4 / 2 (integrate rho Vj (Omega r) r 2 pi r dr): with the continuous
    jet's second moment in place of the slabs', the rate returns the torque."""
    rho, vj, radius, torque = 1.225, 13.0, 0.07, 0.05
    j = math.pi * radius**4 / 2
    omega = swirl_rate(torque, vj, rho, j, 1)
    assert rho * vj * omega * math.pi * radius**4 / 2 == pytest.approx(torque, rel=1e-12)
    assert swirl_rate(torque, vj, rho, j, -1) == -omega
    assert swirl_rate(0.0, vj, rho, j, 1) == 0.0
    assert swirl_rate(torque, 0.0, rho, j, 1) == 0.0
