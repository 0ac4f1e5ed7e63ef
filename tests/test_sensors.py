"""Sensor models against numbers derived by hand: noise statistics from the densities, the
Gauss-Markov variance and autocorrelation, latency, the ISA table, field geometry; and
determinism (one stream per sensor, reset == fresh).

Tolerances come from the record length: a sample standard deviation of n independent
normals has a relative standard error 1/sqrt(2n); a sample variance sqrt(2/n). Each test
allows at least 4 standard errors, so with the fixed seeds here a failure is a model error,
not bad luck.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from tailsitter import quaternion, resources, seeding
from tailsitter.errors import FieldError
from tailsitter.params import VehicleParams, load_vehicle, with_overrides
from tailsitter.sensors import (
    TELEMETRY_COLUMNS,
    Barometer,
    BarometerSpec,
    Gnss,
    GnssSpec,
    Imu,
    ImuSpec,
    Magnetometer,
    MagnetometerSpec,
    Readings,
    SensorSuite,
    SensorSuiteSpec,
    TruthSample,
    pressure_altitude_m,
    truth_sample,
)
from tailsitter.state import VehicleState

G = 9.80665
DEG = math.pi / 180.0
CONTROL_HZ = 100.0

IMU = ImuSpec(
    rate_hz=100.0,
    gyro_noise_density_rad_s_rt_hz=0.004 * DEG,
    gyro_bias_random_walk_rad_s2_rt_hz=0.0,
    gyro_bias_sigma_rad_s=1.0 * DEG,
    gyro_range_rad_s=2000.0 * DEG,
    accel_noise_density_m_s2_rt_hz=100e-6 * G,
    accel_bias_random_walk_m_s3_rt_hz=0.0,
    accel_bias_sigma_m_s2=25e-3 * G,
    accel_range_m_s2=16.0 * G,
)
GNSS = GnssSpec(
    rate_hz=10.0,
    latency_s=0.1,
    horizontal_sigma_m=2.0,
    vertical_sigma_m=3.5,
    correlation_time_s=60.0,
    position_white_sigma_m=0.2,
    velocity_sigma_m_s=0.05,
)
BARO = BarometerSpec(rate_hz=50.0, noise_sigma_pa=1.2, drift_random_walk_pa_rt_s=0.2)
MAG = MagnetometerSpec(
    rate_hz=20.0, field_ned_ut=(21.61, 4.00, 47.13), noise_sigma_ut=0.32, bias_sigma_ut=2.0
)
SUITE = SensorSuiteSpec(imu=IMU, gnss=GNSS, barometer=BARO, magnetometer=MAG)

NOSE_UP = quaternion.vertical(0.0)
# Standing nose up at rest the accelerometer feels the ground's push, 1 g along the nose
# (body x up): by hand, not from attitude_matrix.
AT_REST_SPECIFIC_FORCE = np.array([G, 0.0, 0.0])


def _truth(
    time_s: float = 0.0,
    position: tuple[float, float, float] = (0.0, 0.0, 0.0),
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0),
    attitude: NDArray[np.float64] = NOSE_UP,
    rates: tuple[float, float, float] = (0.0, 0.0, 0.0),
    specific_force: NDArray[np.float64] | None = None,
) -> TruthSample:
    if specific_force is None:
        specific_force = quaternion.attitude_matrix(attitude) @ np.array([0.0, 0.0, -G])
    return TruthSample(
        time_s=time_s,
        position_ned_m=np.array(position, dtype=float),
        velocity_ned_m_s=np.array(velocity, dtype=float),
        attitude=np.asarray(attitude, dtype=float),
        body_rates_rad_s=np.array(rates, dtype=float),
        specific_force_body_m_s2=np.asarray(specific_force, dtype=float),
    )


def _imu_record(imu: Imu, truth: TruthSample, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """n samples (gyro, accel), shape (n, 3) each; the IMU runs at the control rate here."""
    gyro = np.empty((n, 3))
    accel = np.empty((n, 3))
    for k in range(n):
        reading = imu.sample(truth, k)
        assert reading is not None
        gyro[k] = reading.gyro_rad_s
        accel[k] = reading.accel_m_s2
    return gyro, accel


def _state(time_s: float, velocity: tuple[float, float, float]) -> VehicleState:
    return VehicleState(
        time_s=time_s,
        position_ned_m=np.array([1.0, 2.0, -3.0]),
        velocity_ned_m_s=np.array(velocity),
        attitude=NOSE_UP,
        body_rates_rad_s=np.array([0.1, 0.2, 0.3]),
        elevon_left_rad=0.0,
        elevon_right_rad=0.0,
        rudder_rad=0.0,
        thrust_n=0.0,
        propeller_speed_rad_s=0.0,
    )


def test_the_truth_sample_takes_the_mean_acceleration_over_the_tick_less_gravity() -> None:
    """Nose up, belly north (body x up, z north, y east): at the first tick (or no time since
    the last) 1 g along the nose; gaining 0.1 m/s north and 0.05 m/s down in 0.01 s is an
    acceleration of (10, 0, 5) m/s^2 NED, read as (g - 5, 0, 10) in the body, by hand. The
    motion itself is passed through unchanged."""
    later = _state(0.02, (0.1, 0.0, 0.05))
    first = truth_sample(later, None, np.array([0.0, 0.0, G]))
    np.testing.assert_allclose(first.specific_force_body_m_s2, AT_REST_SPECIFIC_FORCE, atol=1e-12)
    same_time = truth_sample(later, later, np.array([0.0, 0.0, G]))
    np.testing.assert_allclose(same_time.specific_force_body_m_s2, AT_REST_SPECIFIC_FORCE, atol=1e-12)
    truth = truth_sample(later, _state(0.01, (0.0, 0.0, 0.0)), np.array([0.0, 0.0, G]))
    np.testing.assert_allclose(truth.specific_force_body_m_s2, [G - 5.0, 0.0, 10.0], atol=1e-9)
    assert truth.time_s == 0.02
    for name in ("position_ned_m", "velocity_ned_m_s", "attitude", "body_rates_rad_s"):
        np.testing.assert_array_equal(getattr(truth, name), getattr(later, name))


# ---- IMU ---------------------------------------------------------------------------------

N_STATIONARY = 20_000  # 200 s at 100 Hz


def test_at_rest_the_accelerometer_reads_minus_g_in_the_body_within_bias_and_noise() -> None:
    truth = _truth()
    np.testing.assert_allclose(truth.specific_force_body_m_s2, AT_REST_SPECIFIC_FORCE, atol=1e-12)
    imu = Imu(IMU, CONTROL_HZ, seeding.stream(3, "sensors.imu"))
    gyro, accel = _imu_record(imu, truth, N_STATIONARY)
    sigma_a = IMU.accel_noise_density_m_s2_rt_hz * math.sqrt(IMU.rate_hz)
    sigma_g = IMU.gyro_noise_density_rad_s_rt_hz * math.sqrt(IMU.rate_hz)
    # The mean error is the constant bias (no random walk here) to 5 standard errors of a mean
    # of 20,000 samples; the bias itself lies within 4.5 sigma of zero.
    mean_error_a = accel.mean(axis=0) - AT_REST_SPECIFIC_FORCE
    np.testing.assert_allclose(
        mean_error_a, imu.accel_bias_m_s2, atol=5.0 * sigma_a / math.sqrt(N_STATIONARY)
    )
    assert np.all(
        np.abs(mean_error_a) < 4.5 * IMU.accel_bias_sigma_m_s2 + 5.0 * sigma_a / math.sqrt(N_STATIONARY)
    )
    np.testing.assert_allclose(
        gyro.mean(axis=0), imu.gyro_bias_rad_s, atol=5.0 * sigma_g / math.sqrt(N_STATIONARY)
    )
    assert np.all(
        np.abs(gyro.mean(axis=0)) < 4.5 * IMU.gyro_bias_sigma_rad_s + 5.0 * sigma_g / math.sqrt(N_STATIONARY)
    )
    # The constant biases are drawn: non-zero, and of the datasheet's size.
    assert np.all(imu.gyro_bias_rad_s != 0.0)


def test_white_noise_standard_deviation_is_density_times_root_rate() -> None:
    truth = _truth(rates=(0.1, -0.2, 0.3))
    imu = Imu(IMU, CONTROL_HZ, seeding.stream(4, "sensors.imu"))
    gyro, accel = _imu_record(imu, truth, N_STATIONARY)
    noise_g = gyro - truth.body_rates_rad_s - imu.gyro_bias_rad_s
    noise_a = accel - truth.specific_force_body_m_s2 - imu.accel_bias_m_s2
    # 0.004 dps/rt-Hz at 100 Hz: 0.04 dps = 6.98e-4 rad/s; 100 ug/rt-Hz: 1 mg = 9.81e-3 m/s^2.
    expected_g = 0.04 * DEG
    expected_a = 1e-3 * G
    # Relative standard error of a sample std of 20,000: 1/sqrt(40,000) = 0.5 %; allow 2.5 %.
    np.testing.assert_allclose(noise_g.std(axis=0), expected_g, rtol=0.025)
    np.testing.assert_allclose(noise_a.std(axis=0), expected_a, rtol=0.025)
    assert imu.white_sigma_gyro_rad_s == pytest.approx(expected_g, rel=1e-12)


def _allan_deviation(y: NDArray[np.float64], m: int) -> NDArray[np.float64]:
    """Non-overlapping Allan deviation per column of y over clusters of m samples
    (IEEE Std 952-1997, Annex C): sqrt(mean((ybar_{k+1} - ybar_k)^2) / 2)."""
    k = len(y) // m
    means = y[: k * m].reshape(k, m, -1).mean(axis=1)
    out: NDArray[np.float64] = np.sqrt(0.5 * np.mean(np.diff(means, axis=0) ** 2, axis=0))
    return out


def test_gyro_allan_deviation_at_one_second_is_the_noise_density() -> None:
    spec = dataclasses.replace(IMU, gyro_bias_sigma_rad_s=0.0)
    imu = Imu(spec, CONTROL_HZ, seeding.stream(5, "sensors.imu"))
    gyro, _ = _imu_record(imu, _truth(), N_STATIONARY)
    # White noise of density N: sigma_A(tau) = N / sqrt(tau), so N itself at tau = 1 s.
    adev = _allan_deviation(gyro, m=100)
    # 199 differences per axis (adjacent ones correlated -1/2): the variance estimate's
    # relative error is sqrt(3/199) = 12 %, the deviation's 6 %; pooled over 3 axes 3.5 %.
    pooled = math.sqrt(float(np.mean(adev**2)))
    assert pooled == pytest.approx(0.004 * DEG, rel=0.15)
    np.testing.assert_allclose(adev, 0.004 * DEG, rtol=0.25)  # each axis: 4 x 6 %


def test_bias_random_walk_increment_variance_is_density_squared_times_time() -> None:
    spec = dataclasses.replace(
        IMU,
        gyro_noise_density_rad_s_rt_hz=0.0,
        accel_noise_density_m_s2_rt_hz=0.0,
        gyro_bias_sigma_rad_s=0.0,
        accel_bias_sigma_m_s2=0.0,
        gyro_bias_random_walk_rad_s2_rt_hz=4e-5,
        accel_bias_random_walk_m_s3_rt_hz=6e-3,
    )
    imu = Imu(spec, CONTROL_HZ, seeding.stream(6, "sensors.imu"))
    truth = _truth()
    gyro, accel = _imu_record(imu, truth, N_STATIONARY)
    bias_g = gyro - truth.body_rates_rad_s
    bias_a = accel - truth.specific_force_body_m_s2
    np.testing.assert_array_equal(bias_g[-1], imu.gyro_bias_rad_s)
    # Increments over T = 1 s (100 samples): 199 disjoint ones per axis, 597 in all, independent
    # normals of variance K^2 T. Relative error of their variance sqrt(2/597) = 5.8 %; allow 25 %.
    for bias, density in ((bias_g, 4e-5), (bias_a, 6e-3)):
        increments = np.diff(bias[::100], axis=0)
        assert float(np.mean(increments**2)) == pytest.approx(density**2 * 1.0, rel=0.25)


def test_readings_saturate_at_the_range() -> None:
    imu = Imu(IMU, CONTROL_HZ, seeding.stream(7, "sensors.imu"))
    truth = _truth(rates=(100.0, -100.0, 0.0), specific_force=np.array([-300.0, 300.0, 0.0]))
    reading = imu.sample(truth, 0)
    assert reading is not None
    assert reading.gyro_rad_s[0] == IMU.gyro_range_rad_s
    assert reading.gyro_rad_s[1] == -IMU.gyro_range_rad_s
    assert abs(reading.gyro_rad_s[2]) < 0.1
    assert reading.accel_m_s2[0] == -IMU.accel_range_m_s2
    assert reading.accel_m_s2[1] == IMU.accel_range_m_s2
    assert IMU.gyro_range_rad_s == pytest.approx(34.9066, abs=1e-4)  # 2000 dps
    assert IMU.accel_range_m_s2 == pytest.approx(156.906, abs=1e-3)  # 16 g


def test_a_slower_imu_samples_every_control_rate_over_rate_ticks() -> None:
    imu = Imu(dataclasses.replace(IMU, rate_hz=25.0), CONTROL_HZ, seeding.stream(8, "sensors.imu"))
    due = [k for k in range(40) if imu.sample(_truth(), k) is not None]
    assert due == list(range(0, 40, 4))
    with pytest.raises(ValueError, match="must divide"):
        Imu(dataclasses.replace(IMU, rate_hz=30.0), CONTROL_HZ, seeding.stream(8, "sensors.imu"))


# ---- GNSS --------------------------------------------------------------------------------


def test_gnss_error_is_a_stationary_gauss_markov_process() -> None:
    tau = 1.0
    spec = dataclasses.replace(
        GNSS, latency_s=0.0, correlation_time_s=tau, position_white_sigma_m=0.0, velocity_sigma_m_s=0.0
    )
    gnss = Gnss(spec, spec.rate_hz, seeding.stream(9, "sensors.gnss"))
    truth = _truth()
    n = 20_000  # 2000 s at 10 Hz: 2000 correlation times
    errors = np.empty((n, 3))
    for k in range(n):
        fix = gnss.sample(truth, k)
        assert fix is not None
        errors[k] = fix.position_ned_m
    sigma = np.array([2.0, 2.0, 3.5])
    unit = errors / sigma
    # Stationary variance sigma^2. For a Gauss-Markov record of length T the sample variance
    # has relative error sqrt(2 tau / T) = 3.2 % per axis, 1.8 % pooled over 3; allow 8 %.
    assert float(np.mean(unit**2)) == pytest.approx(1.0, rel=0.08)
    np.testing.assert_allclose(np.mean(unit**2, axis=0), 1.0, rtol=0.15)
    # Autocorrelation at lag tau (10 fixes) is exp(-1) = 0.368; its standard error is about
    # sqrt(tau / T) = 2.2 % per axis, 1.3 % pooled; allow 0.06.
    lag = round(tau * spec.rate_hz)
    rho = float(np.mean(unit[:-lag] * unit[lag:]) / np.mean(unit**2))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.06)


def test_gnss_starts_in_its_stationary_distribution() -> None:
    spec = dataclasses.replace(GNSS, latency_s=0.0, position_white_sigma_m=0.0)
    first = np.array(
        [
            fix.position_ned_m
            for seed in range(600)
            if (fix := Gnss(spec, 10.0, seeding.stream(seed, "sensors.gnss")).sample(_truth(), 0)) is not None
        ]
    )
    # 600 independent first fixes per axis: the variance's relative error sqrt(2/600) = 5.8 %,
    # pooled horizontal 4 %; allow 20 % (a start at zero would give 1 - exp(-2 dt/tau) = 0.003).
    var = np.mean(first**2, axis=0)
    assert float(np.mean(var[:2])) == pytest.approx(4.0, rel=0.2)
    assert float(var[2]) == pytest.approx(3.5**2, rel=0.25)


def test_gnss_latency_and_rate() -> None:
    spec = dataclasses.replace(
        GNSS, horizontal_sigma_m=0.0, vertical_sigma_m=0.0, position_white_sigma_m=0.0, velocity_sigma_m_s=0.0
    )
    gnss = Gnss(spec, CONTROL_HZ, seeding.stream(10, "sensors.gnss"))
    assert gnss.latency_ticks == 10
    due = []
    for k in range(200):
        t = k / CONTROL_HZ
        fix = gnss.sample(_truth(t, position=(t, 2.0 * t, -3.0 * t), velocity=(1.0, 2.0, -3.0 - t)), k)
        if fix is None:
            continue
        due.append(k)
        assert fix.time_s == t
        if k >= 10:
            # The fix arriving now describes the vehicle 0.1 s ago.
            assert fix.valid_at_s == pytest.approx(t - 0.1, abs=1e-12)
        else:
            assert fix.valid_at_s == 0.0  # before enough history: the oldest sample
        tv = fix.valid_at_s
        np.testing.assert_allclose(fix.position_ned_m, [tv, 2.0 * tv, -3.0 * tv], atol=1e-12)
        np.testing.assert_allclose(fix.velocity_ned_m_s, [1.0, 2.0, -3.0 - tv], atol=1e-12)
    assert due == list(range(0, 200, 10))  # every 100 Hz / 10 Hz = 10 ticks, from tick 0


# ---- barometer ---------------------------------------------------------------------------


def test_barometer_follows_the_isa_table() -> None:
    quiet = dataclasses.replace(BARO, noise_sigma_pa=0.0, drift_random_walk_pa_rt_s=0.0)
    baro = Barometer(quiet, CONTROL_HZ, seeding.stream(11, "sensors.barometer"))
    # ICAO Doc 7488 (ISA) table, geopotential altitude: 0 m 101325 Pa, 1000 m 89874.6 Pa,
    # 2000 m 79495.2 Pa, 5000 m 54019.9 Pa (table values to 0.1 Pa).
    for tick, (height, table_pa) in enumerate(
        ((0.0, 101325.0), (1000.0, 89874.6), (2000.0, 79495.2), (5000.0, 54019.9))
    ):
        reading = baro.sample(_truth(position=(5.0, -7.0, -height)), 2 * tick)
        assert reading is not None
        assert reading.pressure_pa == pytest.approx(table_pa, abs=0.1)
        assert pressure_altitude_m(reading.pressure_pa, BARO.origin_pressure_pa) == pytest.approx(
            height, abs=1e-6
        )
    assert baro.sample(_truth(), 1) is None  # 50 Hz: every other control tick
    # A different origin pressure scales the whole profile.
    assert pressure_altitude_m(0.9 * 85000.0, 85000.0) == pytest.approx(
        pressure_altitude_m(0.9 * 101325.0, 101325.0)
    )


def test_barometer_noise_and_drift() -> None:
    spec = dataclasses.replace(BARO, drift_random_walk_pa_rt_s=0.0)
    baro = Barometer(spec, CONTROL_HZ, seeding.stream(12, "sensors.barometer"))
    n = 10_000
    p = np.array([r.pressure_pa for k in range(2 * n) if (r := baro.sample(_truth(), k)) is not None])
    assert len(p) == n
    # 10,000 samples: the std's relative error 0.7 %; allow 3 %.
    assert float(np.std(p)) == pytest.approx(1.2, rel=0.03)
    assert float(np.mean(p)) == pytest.approx(101325.0, abs=5.0 * 1.2 / math.sqrt(n))
    walk = dataclasses.replace(BARO, noise_sigma_pa=0.0, drift_random_walk_pa_rt_s=0.2)
    baro = Barometer(walk, CONTROL_HZ, seeding.stream(13, "sensors.barometer"))
    d = (
        np.array([r.pressure_pa for k in range(2 * n) if (r := baro.sample(_truth(), k)) is not None])
        - 101325.0
    )
    assert d[-1] == pytest.approx(baro.drift_pa)
    # Increments over 1 s (50 samples): 199 of variance D^2 * 1 s; relative error 10 %, allow 40 %.
    assert float(np.mean(np.diff(d[::50]) ** 2)) == pytest.approx(0.2**2, rel=0.4)


# ---- magnetometer ------------------------------------------------------------------------


def test_magnetometer_rotates_the_field_into_the_body() -> None:
    quiet = dataclasses.replace(MAG, noise_sigma_ut=0.0, bias_sigma_ut=0.0)
    mag = Magnetometer(quiet, CONTROL_HZ, seeding.stream(14, "sensors.magnetometer"))
    b_n, b_e, b_d = MAG.field_ned_ut
    # By hand: level and north, body = NED; nose up, belly north: x = up, y = east, z = north;
    # nose up, belly east: x = up, y = west, z = east.
    cases = [
        (quaternion.IDENTITY, (b_n, b_e, b_d)),
        (quaternion.vertical(0.0), (-b_d, b_e, b_n)),
        (quaternion.vertical(math.pi / 2), (-b_d, -b_n, b_e)),
    ]
    for q, expected in cases:
        reading = mag.sample(_truth(attitude=q), 0)
        assert reading is not None
        np.testing.assert_allclose(reading.field_body_ut, expected, atol=1e-12)
    rng = np.random.default_rng(0)
    norm = math.sqrt(b_n**2 + b_e**2 + b_d**2)
    for _ in range(20):
        q = quaternion.normalize(rng.standard_normal(4))
        reading = mag.sample(_truth(attitude=q), 0)
        assert reading is not None
        assert float(np.linalg.norm(reading.field_body_ut)) == pytest.approx(norm, rel=1e-12)
    assert mag.sample(_truth(), 1) is None  # 20 Hz: every 5th control tick
    assert mag.sample(_truth(), 5) is not None


def test_magnetometer_bias_and_noise() -> None:
    mag = Magnetometer(MAG, CONTROL_HZ, seeding.stream(15, "sensors.magnetometer"))
    n = 10_000
    truth = _truth()
    field = np.array([r.field_body_ut for k in range(5 * n) if (r := mag.sample(truth, k)) is not None])
    error = field - quaternion.attitude_matrix(NOSE_UP) @ np.array(MAG.field_ned_ut)
    # Mean: the constant bias to 5 standard errors (0.32 / 100 uT); std: 0.32 uT to 3 %.
    np.testing.assert_allclose(error.mean(axis=0), mag.bias_ut, atol=5.0 * 0.32 / math.sqrt(n))
    np.testing.assert_allclose(error.std(axis=0), 0.32, rtol=0.03)
    assert np.all(mag.bias_ut != 0.0)


# ---- the suite: determinism and independent streams --------------------------------------


def _run(suite: SensorSuite, ticks: int) -> list[Readings]:
    out = []
    for k in range(ticks):
        t = k / CONTROL_HZ
        q = quaternion.from_axis_angle((1.0, 2.0, 3.0), 0.01 * k)
        out.append(
            suite.sample(_truth(t, position=(t, 0.5 * t, -2.0 * t), attitude=q, rates=(0.1, 0.0, -0.1)))
        )
    return out


def _flat(readings: list[Readings]) -> NDArray[np.float64]:
    values: list[float] = []
    for r in readings:
        if r.imu is not None:
            values += [*r.imu.gyro_rad_s, *r.imu.accel_m_s2]
        if r.gnss is not None:
            values += [r.gnss.valid_at_s, *r.gnss.position_ned_m, *r.gnss.velocity_ned_m_s]
        if r.barometer is not None:
            values.append(r.barometer.pressure_pa)
        if r.magnetometer is not None:
            values += list(r.magnetometer.field_body_ut)
    return np.array(values)


def test_same_seed_is_bit_identical_and_reset_equals_fresh() -> None:
    a = _flat(_run(SensorSuite(SUITE, control_rate_hz=CONTROL_HZ, seed=42), 300))
    b = _flat(_run(SensorSuite(SUITE, control_rate_hz=CONTROL_HZ, seed=42), 300))
    np.testing.assert_array_equal(a, b)
    suite = SensorSuite(SUITE, control_rate_hz=CONTROL_HZ, seed=42)
    _run(suite, 123)
    suite.reset()
    assert suite.tick == 0
    np.testing.assert_array_equal(_flat(_run(suite, 300)), a)
    other = _flat(_run(SensorSuite(SUITE, control_rate_hz=CONTROL_HZ, seed=43), 300))
    assert a.shape == other.shape
    # Every noisy number differs (the GNSS valid times, about 1 % of them, do not).
    assert np.count_nonzero(a != other) > 0.98 * a.size


def test_each_sensor_has_its_own_stream() -> None:
    seed = 7
    suite_readings = _run(SensorSuite(SUITE, control_rate_hz=CONTROL_HZ, seed=seed), 200)
    alone = Imu(IMU, CONTROL_HZ, seeding.stream(seed, "sensors.imu"))
    gnss = Gnss(GNSS, CONTROL_HZ, seeding.stream(seed, "sensors.gnss"))
    for k, r in enumerate(suite_readings):
        t = k / CONTROL_HZ
        q = quaternion.from_axis_angle((1.0, 2.0, 3.0), 0.01 * k)
        truth = _truth(t, position=(t, 0.5 * t, -2.0 * t), attitude=q, rates=(0.1, 0.0, -0.1))
        mine = alone.sample(truth, k)
        fix = gnss.sample(truth, k)
        assert r.imu is not None
        assert mine is not None
        np.testing.assert_array_equal(r.imu.gyro_rad_s, mine.gyro_rad_s)
        np.testing.assert_array_equal(r.imu.accel_m_s2, mine.accel_m_s2)
        assert (r.gnss is None) == (fix is None)
        if r.gnss is not None and fix is not None:
            np.testing.assert_array_equal(r.gnss.position_ned_m, fix.position_ned_m)
    # Changing another sensor (a noisier, slower GNSS) leaves the IMU's numbers alone.
    changed = dataclasses.replace(SUITE, gnss=dataclasses.replace(GNSS, rate_hz=5.0, horizontal_sigma_m=9.0))
    other = _run(SensorSuite(changed, control_rate_hz=CONTROL_HZ, seed=seed), 200)
    for r, s in zip(suite_readings, other, strict=True):
        assert r.imu is not None
        assert s.imu is not None
        np.testing.assert_array_equal(r.imu.gyro_rad_s, s.imu.gyro_rad_s)


def test_telemetry_holds_the_last_value_and_is_nan_before_the_first() -> None:
    suite = SensorSuite(SUITE, control_rate_hz=CONTROL_HZ, seed=1)
    first = suite.telemetry(Readings())
    assert tuple(first) == TELEMETRY_COLUMNS
    assert all(math.isnan(v) for v in first.values())
    rows = []
    for r in _run(suite, 12):
        rows.append(suite.telemetry(r))
    # Tick 0: every sensor fires. Ticks 1-9: the IMU changes, the GNSS value is held.
    assert rows[0]["gnss_valid_at_s"] == 0.0
    assert rows[1]["imu_gyro_p_rad_s"] != rows[0]["imu_gyro_p_rad_s"]
    assert rows[9]["gnss_north_m"] == rows[0]["gnss_north_m"]
    assert rows[10]["gnss_north_m"] != rows[0]["gnss_north_m"]
    assert rows[1]["baro_pressure_pa"] == rows[0]["baro_pressure_pa"]
    assert rows[2]["baro_pressure_pa"] != rows[0]["baro_pressure_pa"]
    assert rows[4]["mag_x_ut"] == rows[0]["mag_x_ut"]
    assert rows[5]["mag_x_ut"] != rows[0]["mag_x_ut"]
    assert all(math.isfinite(v) for v in rows[-1].values())
    suite.reset()
    assert math.isnan(suite.telemetry(Readings())["baro_pressure_pa"])


def test_suite_refuses_rates_that_do_not_divide_the_control_rate() -> None:
    with pytest.raises(FieldError) as error:
        SensorSuite(SUITE, control_rate_hz=30.0, seed=0)
    assert error.value.key == "imu.rate_hz"
    with pytest.raises(FieldError) as error:
        SensorSuite(
            dataclasses.replace(SUITE, gnss=dataclasses.replace(GNSS, latency_s=0.015)),
            control_rate_hz=100.0,
            seed=0,
        )
    assert error.value.key == "gnss.latency_s"


# ---- the vehicle file --------------------------------------------------------------------


def test_pogo_carries_its_datasheet_sensors(pogo: VehicleParams) -> None:
    s = pogo.sensors
    assert s is not None
    s.check_rates(CONTROL_HZ)
    # Unit conversions by hand: 0.004 dps/rt-Hz, 2000 dps, 100 ug/rt-Hz, 16 g, 2.5 m CEP.
    assert s.imu.gyro_noise_density_rad_s_rt_hz == pytest.approx(6.9813e-5, rel=1e-4)
    assert s.imu.gyro_range_rad_s == pytest.approx(2000.0 * math.pi / 180.0, rel=1e-5)
    assert s.imu.accel_noise_density_m_s2_rt_hz == pytest.approx(9.80665e-4, rel=1e-4)
    assert s.imu.accel_range_m_s2 == pytest.approx(16.0 * 9.80665, rel=1e-5)
    assert s.gnss.horizontal_sigma_m == pytest.approx(2.5 / math.sqrt(2.0 * math.log(2.0)), rel=1e-4)
    assert s.barometer.noise_sigma_pa == pytest.approx(0.012 * 100.0)
    # The field at Provo: ~52 uT, dipping ~65 deg, declination ~10.5 deg east.
    n, e, d = s.magnetometer.field_ned_ut
    assert math.sqrt(n * n + e * e + d * d) == pytest.approx(52.0, abs=0.1)
    assert math.degrees(math.atan2(d, math.hypot(n, e))) == pytest.approx(65.0, abs=0.2)
    assert math.degrees(math.atan2(e, n)) == pytest.approx(10.5, abs=0.2)


def test_sensor_overrides_and_a_vehicle_without_sensors_round_trip(
    pogo: VehicleParams, tmp_path: Path
) -> None:
    slower = with_overrides(pogo, {"sensors.imu.rate_hz": 50.0}, "x")
    assert slower.sensors is not None
    assert pogo.sensors is not None
    assert slower.sensors.imu.rate_hz == 50.0
    assert slower.sensors.gnss == pogo.sensors.gnss
    assert with_overrides(pogo, {}, "x") == pogo
    bare = dataclasses.replace(pogo, sensors=None)
    assert with_overrides(bare, {}, "x") == bare
    assert with_overrides(bare, {"mass.mass_kg": 0.4}, "x").sensors is None
    # A file without the [sensors] tables loads, with none.
    text = (resources.models_dir() / "pogo.toml").read_text()
    path = tmp_path / "plain.toml"
    path.write_text(text.split("[sensors.imu]")[0])
    assert load_vehicle(path).sensors is None
