"""The INS error-state EKF (tailsitter/estimation/ins.py) against truth generated here (no
MuJoCo): the vehicle standing nose-up at rest, and a smooth hover-like 3-D manoeuvre with
analytic position, velocity and body rates. Truth goes through pogo's seeded SensorSuite at
100 Hz. Bounds are derived from the sensor model in the comments, independently of the filter.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import NDArray

from tailsitter import quaternion as quat
from tailsitter.estimation import ERROR_STATE_SLICES, InitialSigmas, InsEkf, attitude_error
from tailsitter.params import load_vehicle
from tailsitter.sensors import Readings, SensorSuite, SensorSuiteSpec, TruthSample

RATE_HZ = 100.0
DT = 1.0 / RATE_HZ
Array = NDArray[np.float64]


def _vehicle() -> tuple[SensorSuiteSpec, float]:
    vehicle = load_vehicle("pogo")
    assert vehicle.sensors is not None
    return vehicle.sensors, vehicle.environment.gravity_m_s2


SPEC, GRAVITY = _vehicle()
G_NED = np.array([0.0, 0.0, GRAVITY])


def rest_truth(duration_s: float) -> list[TruthSample]:
    """Standing nose-up (belly north) at the origin: specific force A(q) (0 - g_ned)."""
    q = quat.vertical(0.0)
    f = quat.attitude_matrix(q) @ -G_NED
    n = round(duration_s * RATE_HZ) + 1
    return [TruthSample(k * DT, np.zeros(3), np.zeros(3), q, np.zeros(3), f) for k in range(n)]


def _position(t: float) -> Array:
    return np.array(
        [1.5 * math.sin(0.4 * t), math.sin(0.3 * t + 0.5) - math.sin(0.5), -5.0 - math.sin(0.25 * t)]
    )


def _velocity(t: float) -> Array:
    return np.array([0.6 * math.cos(0.4 * t), 0.3 * math.cos(0.3 * t + 0.5), -0.25 * math.cos(0.25 * t)])


def _rates(t: float) -> Array:
    # Body rates up to 0.3 rad/s: the attitude wanders some 20-50 deg about the nose-up hover.
    return np.array(
        [0.3 * math.sin(0.35 * t), 0.25 * math.sin(0.45 * t + 1.0), 0.2 * math.sin(0.3 * t + 2.0)]
    )


def manoeuvre_truth(duration_s: float, substeps: int = 4) -> list[TruthSample]:
    """1-1.5 m sinusoids in N, E, D (periods 16-25 s) and slow sinusoidal body rates from a
    nose-up hover turned 0.3 rad. The attitude integrates the analytic rates by midpoint
    rotations, ``substeps`` per tick (error ~ |w|^2 |dw/dt| h^3 per step, ~1e-8 rad over the
    run); the specific force is the TruthSample definition, A(q_k) ((v_k - v_{k-1})/T - g)."""
    q = quat.vertical(0.3)
    h = DT / substeps
    out: list[TruthSample] = []
    v_prev = _velocity(-DT)
    for k in range(round(duration_s * RATE_HZ) + 1):
        t = k * DT
        if k > 0:
            for j in range(substeps):
                q = quat.compose(quat.from_rotation_vector(_rates((k - 1) * DT + (j + 0.5) * h) * h), q)
            q = quat.normalize(q)
        v = _velocity(t)
        f = quat.attitude_matrix(q) @ ((v - v_prev) / DT - G_NED)
        v_prev = v
        out.append(TruthSample(t, _position(t), v, q.copy(), _rates(t), f))
    return out


@dataclasses.dataclass
class Run:
    errors: Array  # (n, 9): error_state per tick
    variances: Array  # (n, 22): the diagonal of the covariance per tick
    gyro_bias_error: Array  # (n, 3): estimate - truth, rad/s
    accel_bias_error: Array  # (n, 3): estimate - truth, m/s^2
    estimates: Array  # (n, 10): position, velocity, quaternion
    nees9: Array  # (n,): 9-dof NEES per tick
    ekf: InsEkf
    suite: SensorSuite


def run(
    truths: list[TruthSample],
    seed: int,
    *,
    spec: SensorSuiteSpec = SPEC,
    edit: Callable[[Readings], Readings] | None = None,
) -> Run:
    suite = SensorSuite(spec, control_rate_hz=RATE_HZ, seed=seed)
    ekf = InsEkf(spec, gravity_m_s2=GRAVITY, control_rate_hz=RATE_HZ, initial=truths[0])
    n = len(truths)
    errors, variances = np.empty((n, 9)), np.empty((n, 22))
    bg, ba, est, nees = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 10)), np.empty(n)
    for k, truth in enumerate(truths):
        readings = suite.sample(truth)
        ekf.update(edit(readings) if edit is not None else readings)
        e = ekf.error_state(truth)
        P = ekf.covariance
        errors[k], variances[k] = e, np.diag(P)
        nees[k] = e @ np.linalg.solve(P[:9, :9], e)
        bg[k] = ekf.gyro_bias_rad_s - suite.imu.gyro_bias_rad_s
        ba[k] = ekf.accel_bias_m_s2 - suite.imu.accel_bias_m_s2
        est[k] = np.concatenate((ekf.position_ned_m, ekf.velocity_ned_m_s, ekf.attitude))
    return Run(errors, variances, bg, ba, est, nees, ekf, suite)


@pytest.fixture(scope="module")
def at_rest() -> Run:
    return run(rest_truth(120.0), seed=1)


@pytest.fixture(scope="module")
def manoeuvre() -> Run:
    return run(manoeuvre_truth(120.0), seed=1)


def _static_attitude_covariance(q: Array, sigmas: InitialSigmas) -> Array:
    """The attitude covariance at rest once the white noise has averaged out, by hand.

    Standing still with the position known, the averaged accelerometer reads
    ``f = A(q)(-g) + [f x] dtheta + b_a`` and the magnetometer ``m = A(q) B + [m x] dtheta + b_m``
    (local attitude error; the two are the filter's measurement Jacobians, Sola 2017 Sec. 7);
    neither tells a tilt from an accelerometer bias nor a heading from a hard-iron bias. The
    information form of that static linear-Gaussian problem, unknowns (dtheta, b_a, b_m)
    with their priors (2 deg; the spec's bias sigmas) and the averaged readings taken as
    exact, gives the attitude block of the posterior covariance."""
    A = quat.attitude_matrix(q)
    f = A @ -G_NED
    m = A @ np.array(SPEC.magnetometer.field_ned_ut)

    def skew(w: Array) -> Array:
        return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])

    H = np.zeros((6, 9))
    H[0:3, 0:3], H[0:3, 3:6] = skew(f), np.eye(3)
    H[3:6, 0:3], H[3:6, 6:9] = skew(m), np.eye(3)
    prior = np.diag(
        [sigmas.attitude_rad**-2] * 3
        + [SPEC.imu.accel_bias_sigma_m_s2**-2] * 3
        + [SPEC.magnetometer.bias_sigma_ut**-2] * 3
    )
    # Exact readings: a very small measurement variance (1e-8 of the squared units).
    info: Array = prior + H.T @ H / 1e-8
    cov = np.asarray(np.linalg.inv(info), dtype=np.float64)
    return cov[0:3, 0:3]


def test_attitude_covariance_at_rest_matches_the_static_bound(at_rest: Run) -> None:
    """At rest the tilt is only as good as the accelerometer bias is known (25 mg, ~1.4 deg, the
    tilt-bias ambiguity) and the heading as the hard-iron bias (2 uT of a 22 uT horizontal
    field, ~5 deg), each combined with the 2 deg initial sigma and with each other: the
    hand-derived static posterior is (1.89, 1.03, 1.06) deg on body (x, y, z). The filter's
    attitude sigmas after 120 s must lie within [0.85, 1.05] of it. Above: the white noise not
    yet averaged and the bias random walks add a few %. Below: an EKF linearised about its
    changing estimate gains information along the unobservable tilt/bias directions that it
    does not have (Huang, Mourikis & Roumeliotis 2010); with the spec's random walks that
    stays near 10 % over 2 min (0.93 vs 1.03 deg on y; without them it grows without
    bound)."""
    expected = np.sqrt(np.diag(_static_attitude_covariance(quat.vertical(0.0), InitialSigmas())))
    got = np.sqrt(at_rest.variances[-1, ERROR_STATE_SLICES["attitude"]])
    assert np.all(got <= 1.05 * expected), (got, expected)
    assert np.all(got >= 0.85 * expected), (got, expected)
    # And the errors of this realisation within 3 sigma of that bound on every axis (a 0.3 %
    # event per axis for a consistent filter), the RMS within the bound's RMS over the last
    # 100 s times 3 (its sum of squares is at most a chi-square(3)-like draw).
    tail = at_rest.errors[2000:, 6:9]
    assert np.all(np.abs(tail) <= 3.0 * expected)
    rms = math.sqrt(float(np.mean(np.sum(tail**2, axis=1))))
    assert rms <= 3.0 * math.sqrt(float(np.sum(expected**2)))


def test_manoeuvre_attitude_error_below_one_degree(manoeuvre: Run) -> None:
    """Rotating the body against gravity and the field separates the biases from the attitude,
    so the issue's 1 deg holds once the filter settles: after 10 s the accelerometer bias
    sigma is ~0.01 m/s^2 (~0.06 deg of tilt) and the gyro white noise over a 20 Hz
    magnetometer interval is 7e-5 rad/s/rt-Hz * sqrt(0.05 s) = 0.001 deg. The RMS after 10 s
    must be below 1 deg and below 3x the filter's own RMS sigma (consistency)."""
    tail = slice(1000, None)
    err = manoeuvre.errors[tail, 6:9]
    rms = math.degrees(math.sqrt(float(np.mean(np.sum(err**2, axis=1)))))
    sigma_rms = math.degrees(math.sqrt(float(np.mean(np.sum(manoeuvre.variances[tail, 6:9], axis=1)))))
    assert rms <= 1.0
    assert rms <= 3.0 * sigma_rms


@pytest.mark.parametrize("case", ["at_rest", "manoeuvre"])
def test_position_error_bounded_by_the_gnss_model(case: str, request: pytest.FixtureRequest) -> None:
    """Position, from the GNSS error model. The fixes read truth + e + white, with e a
    Gauss-Markov error (2.12 m horizontal, 3.6 m vertical, tau 60 s): a filter that takes the
    fixes as they are is wrong by e, so the stationary GM sigma is the honest bound for a
    cold start. Here the start position is known to 0.1 m, so the filter learns e at once and
    then follows its slow change through the 0.05 m/s GNSS velocities; the position error
    grows no faster than the integrated velocity noise, sqrt(0.1^2 + 0.05^2 * T * 0.1 s)
    = 0.2 m at T = 120 s (the barometer holds the height tighter). Assert the per-axis RMS
    over the run below twice that (a chi-square(1)-like realisation) and every axis below
    the GM sigma."""
    r: Run = request.getfixturevalue(case)
    gnss = SPEC.gnss
    T = 120.0
    bound = math.sqrt(0.1**2 + gnss.velocity_sigma_m_s**2 * T / gnss.rate_hz)
    rms = np.sqrt(np.mean(r.errors[:, 0:3] ** 2, axis=0))
    assert np.all(rms <= 2.0 * bound), rms
    gm = np.array([gnss.horizontal_sigma_m, gnss.horizontal_sigma_m, gnss.vertical_sigma_m])
    assert np.all(np.abs(r.errors[:, 0:3]) <= gm)


def test_cold_start_position_error_is_the_gnss_error() -> None:
    """Started 10 m off (sigma 10 m), the filter cannot tell its position error from the GNSS
    Gauss-Markov error: the fixes fix p + e only, and p is known to stay put, so the horizontal
    position is the mean of a GM process observed for T = 20 s. The Fisher information of an
    Ornstein-Uhlenbeck process's mean from a continuous stationary record is
    (1 + T / (2 tau)) / sigma^2 (the OU likelihood; Kutoyants 2004, "Statistical Inference for
    Ergodic Diffusion Processes", Sec. 2.1), so with the prior the sigma per axis is
    (1.167 / 2.12^2 + 1 / 10^2)^-1/2 = 1.93 m: the GM sigma, the honest cold-start bound. The
    filter's own sigma must match that within 2 % (the 0.2 m white noise and the 10 Hz sampling
    differ from a continuous noise-free record by well under 1 %), the error of the
    realisation lie within 3 sigma."""
    duration = 20.0
    truths = rest_truth(duration)
    start = dataclasses.replace(truths[0], position_ned_m=np.array([6.0, -8.0, 0.0]))
    suite = SensorSuite(SPEC, control_rate_hz=RATE_HZ, seed=3)
    ekf = InsEkf(
        SPEC,
        gravity_m_s2=GRAVITY,
        control_rate_hz=RATE_HZ,
        initial=start,
        sigmas=InitialSigmas(position_m=10.0),
    )
    for truth in truths:
        ekf.update(suite.sample(truth))
    gnss = SPEC.gnss
    information = (1.0 + duration / (2.0 * gnss.correlation_time_s)) / gnss.horizontal_sigma_m**2
    expected = (information + 10.0**-2) ** -0.5
    sigma = np.sqrt(np.diag(ekf.covariance)[0:2])
    np.testing.assert_allclose(sigma, expected, rtol=0.02)
    error = ekf.error_state(truths[-1])[0:2]
    assert np.all(np.abs(error) <= 3.0 * expected)


@pytest.mark.parametrize("case", ["at_rest", "manoeuvre"])
def test_gyro_bias_converges(case: str, request: pytest.FixtureRequest) -> None:
    """The drawn constant gyro bias (sigma 1 deg/s = 17.5 mrad/s) is learned: after 60 s each
    axis within 1 mrad/s (under 6 % of the bias sigma) and the error norm under 5 % of the drawn
    bias. The bound against the bias's own wander: the random walk 3.9e-5 rad/s^2/rt-Hz moves
    it 0.3 mrad/s per minute, which the filter tracks; 1 mrad/s leaves 3x of that."""
    r: Run = request.getfixturevalue(case)
    drawn = float(np.linalg.norm(r.suite.imu.gyro_bias_rad_s))
    late = r.gyro_bias_error[6000:]
    assert np.all(np.abs(late) <= 1e-3)
    assert float(np.max(np.linalg.norm(late, axis=1))) <= 0.05 * drawn


def test_vertical_axis_gyro_bias_needs_the_magnetometer() -> None:
    """At rest the accelerometer sees only tilt, so the gyro bias about the vertical (body x of
    the nose-up vehicle) is unobservable without the magnetometer, and the heading drifts by
    that bias times the time; with the magnetometer it is learned from the heading drift. Seed 2
    draws b_x = -13.5 mrad/s (0.78 sigma): 30 s of it, unlearned, is 23 deg of heading. Assert
    the blind run's heading error above 5 deg and its bias error above a quarter of the drawn
    bias, the seeing run's bias error below 1 mrad/s and heading error below 2 deg (its
    static heading sigma, ~1.9 deg at 1 sigma, from the hard-iron bias; this seed's is
    0.4 deg). The blind filter's own sigma of b_x falls all the same (0.0175 -> 0.0103 rad/s
    in 30 s): the EKF's linearisation about a wrong, drifting heading lends it information it
    does not have, the known EKF observability inconsistency (Huang, Mourikis & Roumeliotis
    2010, "Observability-based rules for designing consistent EKF SLAM estimators"), so the
    test does not rely on that sigma."""

    def no_mag(r: Readings) -> Readings:
        return dataclasses.replace(r, magnetometer=None)

    truths = rest_truth(30.0)
    blind = run(truths, seed=2, edit=no_mag)
    seeing = run(truths, seed=2)
    drawn = float(blind.suite.imu.gyro_bias_rad_s[0])
    assert abs(drawn) > 0.01  # the seed's draw that the numbers above assume
    assert abs(math.degrees(blind.errors[-1, 6])) > 5.0
    assert abs(blind.gyro_bias_error[-1, 0]) > 0.25 * abs(drawn)
    assert abs(seeing.gyro_bias_error[-1, 0]) <= 1e-3
    assert abs(math.degrees(seeing.errors[-1, 6])) <= 2.0


def _chi_square_quantile(k: int, p: float) -> float:
    """Wilson-Hilferty: chi2_k quantile ~ k (1 - 2/(9k) + z sqrt(2/(9k)))^3 (Johnson, Kotz &
    Balakrishnan 1994, Eq. 18.24; better than 0.1 % for k > 100)."""
    z = {0.025: -1.959964, 0.975: 1.959964}[p]
    c = 2.0 / (9.0 * k)
    return k * (1.0 - c + z * math.sqrt(c)) ** 3


def test_nees_is_consistent() -> None:
    """9-dof NEES (position, velocity, attitude) over independent seeds: each seed draws the
    sensor errors and the initial estimate error from the filter's prior, N(0, P0) in
    position, velocity and attitude (a Monte-Carlo NEES needs both; the barometer's drift
    starts at zero in the sensor model, so its prior sigma is set near zero here). Samples
    from one run are strongly correlated in time (the biases are constants, the GM error
    lives a minute), so one sample per seed, at t = 15 s: the sum over N seeds is
    chi-square(9N) for a consistent filter (Bar-Shalom, Li & Kirubarajan 2001, "Estimation
    with Applications to Tracking and Navigation", Sec. 5.4.2), and the average NEES must lie
    in the two-sided 95 % interval chi2_{9N}(0.025, 0.975) / N: [6.8, 11.6] for N = 12."""
    truths = manoeuvre_truth(15.0)
    sigmas = InitialSigmas(baro_offset_pa=1e-3)
    nees = []
    for seed in range(100, 112):
        rng = np.random.default_rng(seed)
        t0 = truths[0]
        start = dataclasses.replace(
            t0,
            position_ned_m=t0.position_ned_m + sigmas.position_m * rng.standard_normal(3),
            velocity_ned_m_s=t0.velocity_ned_m_s + sigmas.velocity_m_s * rng.standard_normal(3),
            # Estimate = truth rotated back by the drawn local error: truth = exp(e) (x) estimate.
            attitude=quat.compose(
                quat.from_rotation_vector(-sigmas.attitude_rad * rng.standard_normal(3)), t0.attitude
            ),
        )
        suite = SensorSuite(SPEC, control_rate_hz=RATE_HZ, seed=seed)
        ekf = InsEkf(SPEC, gravity_m_s2=GRAVITY, control_rate_hz=RATE_HZ, initial=start, sigmas=sigmas)
        for truth in truths:
            ekf.update(suite.sample(truth))
        e = ekf.error_state(truths[-1])
        nees.append(float(e @ np.linalg.solve(ekf.covariance[:9, :9], e)))
    n = len(nees)
    low, high = _chi_square_quantile(9 * n, 0.025) / n, _chi_square_quantile(9 * n, 0.975) / n
    assert low <= float(np.mean(nees)) <= high, (np.mean(nees), low, high)


def test_delayed_fix_equals_a_fix_fused_on_time() -> None:
    """The rewind-and-replay: a filter given each fix 0.1 s late (the sensor's latency) ends, at
    the tick a fix arrives, exactly where a filter of a zero-latency spec ends that was given
    the same fixes (those arrived by then) at their valid times, with the same IMU, barometer
    and magnetometer readings. To 1e-9: only rounding may differ."""
    truths = manoeuvre_truth(2.0)
    suite = SensorSuite(SPEC, control_rate_hz=RATE_HZ, seed=5)
    # The first two fixes (ticks 0 and 10) both describe t = 0 (the receiver's history is not
    # yet full): drop them, so that every tick of the on-time stream holds at most one fix.
    late = [
        dataclasses.replace(r, gnss=None) if k <= 10 else r
        for k, r in enumerate(suite.sample(t) for t in truths)
    ]
    lag = round(SPEC.gnss.latency_s * RATE_HZ)
    no_lag = dataclasses.replace(SPEC, gnss=dataclasses.replace(SPEC.gnss, latency_s=0.0))
    a = InsEkf(SPEC, gravity_m_s2=GRAVITY, control_rate_hz=RATE_HZ, initial=truths[0])
    checked = 0
    for k, r in enumerate(late):
        a.update(r)
        if r.gnss is None or k % 50:
            continue
        # The on-time stream up to tick k: each fix arrived by k moved back to its valid tick.
        on_time = [dataclasses.replace(x, gnss=None) for x in late[: k + 1]]
        for j, x in enumerate(late[: k + 1]):
            if x.gnss is not None:
                fix = dataclasses.replace(x.gnss, time_s=x.gnss.valid_at_s)
                on_time[j - lag] = dataclasses.replace(on_time[j - lag], gnss=fix)
        b = InsEkf(no_lag, gravity_m_s2=GRAVITY, control_rate_hz=RATE_HZ, initial=truths[0])
        for x in on_time:
            b.update(x)
        for name in ("position_ned_m", "velocity_ned_m_s", "attitude", "gyro_bias_rad_s"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-9, atol=1e-15)
        checked += 1
    assert checked == 4


def test_same_seed_is_bit_identical_and_reset_restarts() -> None:
    truths = manoeuvre_truth(5.0)
    first, second = run(truths, seed=7), run(truths, seed=7)
    assert np.array_equal(first.estimates, second.estimates)
    assert np.array_equal(first.ekf.covariance, second.ekf.covariance)
    other = run(truths, seed=8)
    assert not np.array_equal(first.estimates, other.estimates)
    # reset(): the filter and the suite from scratch give the same numbers again.
    ekf, suite = first.ekf, first.suite
    ekf.reset()
    suite.reset()
    for truth in truths:
        ekf.update(suite.sample(truth))
    assert np.array_equal(ekf.covariance, second.ekf.covariance)
    assert np.array_equal(ekf.attitude, second.ekf.attitude)


def test_error_convention_and_telemetry() -> None:
    """error_state's attitude part is the local error of the filter: truth = compose(exp(e),
    estimate); telemetry has the estimate's numbers under unit-bearing names."""
    truths = rest_truth(0.0)
    ekf = InsEkf(SPEC, gravity_m_s2=GRAVITY, control_rate_hz=RATE_HZ, initial=truths[0])
    phi = np.array([0.01, -0.02, 0.015])
    rotated = quat.compose(quat.from_rotation_vector(phi), truths[0].attitude)
    shifted = dataclasses.replace(truths[0], attitude=rotated, position_ned_m=np.array([1.0, 2.0, 3.0]))
    e = ekf.error_state(shifted)
    np.testing.assert_allclose(e[6:9], phi, atol=1e-12)
    np.testing.assert_allclose(e[0:3], [1.0, 2.0, 3.0])
    np.testing.assert_allclose(attitude_error(truths[0].attitude, rotated), phi, atol=1e-12)
    tm = ekf.telemetry()
    q = truths[0].attitude
    assert [tm[f"est_q{i}"] for i in range(1, 5)] == pytest.approx(list(q))
    assert tm["est_north_m"] == 0.0
    assert tm["est_sigma_north_m"] == pytest.approx(0.1)
    assert tm["est_sigma_attitude_x_deg"] == pytest.approx(2.0)
    assert all(math.isfinite(v) for v in tm.values())
