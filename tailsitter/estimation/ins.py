"""A loosely coupled INS: an error-state extended Kalman filter driven by the IMU and corrected
by GNSS position and velocity, the barometer and the magnetometer.

Frames and attitude as everywhere (:mod:`tailsitter.state`): NED inertial, FRD body, the
paper's scalar-last quaternion ``q`` of the body relative to NED, ``A(q)`` NED -> body,
``C = A(q)^T`` body -> NED.

The nominal state (Sola 2017, "Quaternion kinematics for the error-state Kalman filter",
Sec. 5, without its gravity state): position ``p`` (m, NED, from the run's origin),
velocity ``v`` (m/s, NED), attitude ``q``, gyro bias ``b_g`` (rad/s, body), accelerometer bias
``b_a`` (m/s^2, body), the GNSS position error ``e`` (m, NED; first-order Gauss-Markov, the
sensor model's :class:`~tailsitter.sensors.specs.GnssSpec`), the barometer's pressure offset
``b_p`` (Pa, a random walk, :class:`~tailsitter.sensors.specs.BarometerSpec`) and the
magnetometer's hard-iron bias ``b_m`` (uT, body, constant).

The error state, in this order (22 components; ``ERROR_STATE_SLICES``)::

    dp (3) dv (3) dtheta (3) db_g (3) db_a (3) de (3) db_p (1) db_m (3)

The attitude error is LOCAL (body axes): the true attitude is the estimate followed by the
small rotation ``dtheta`` about the body axes, ``q_true = compose(exp(dtheta), q_est)``
(Hamilton ``q_est * dq``, the local perturbation of Sola 2017 Sec. 4 and 5.3), so
``C_true = C_est (I + [dtheta]x)``. Every other component is additive, true minus estimate.

The magnetometer's hard-iron bias is in the state (not an inflated measurement noise): it is
constant through a run, so treating it as white noise would let the filter average it away
and claim a heading it does not have. With it in the state, heading is only as good as the
bias is separable from it. At rest, not at all: the heading sigma stays near
``(1 / sigma_att0^2 + |B_horizontal|^2 / bias_sigma_ut^2)^-1/2``, ~1.9 deg for pogo.
Attitude changes and horizontal acceleration seen by GNSS make both observable.

GNSS latency: each fix is fused at its ``valid_at_s``. The filter keeps, per control tick,
the posterior and the measurements applied at that tick for the last ``latency`` seconds
(plus a margin); a delayed fix rewinds to the tick it describes, is fused there, and the
stored IMU inputs and later barometer and magnetometer readings are replayed to now (the
"filter recalculation" of Groves 2013, "Principles of GNSS, Inertial, and Multisensor
Integrated Navigation Systems", 2nd ed., Ch. 3, on measurement time lags).
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from tailsitter import quaternion as quat
from tailsitter.sensors.barometer import ISA_EXPONENT, ISA_LAPSE_PER_M, isa_pressure_pa
from tailsitter.sensors.readings import (
    BarometerReading,
    GnssReading,
    ImuReading,
    MagnetometerReading,
    Readings,
    TruthSample,
)
from tailsitter.sensors.specs import SensorSuiteSpec

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

# Error-state layout.
N_ERROR = 22
DP = slice(0, 3)
DV = slice(3, 6)
DTH = slice(6, 9)
DBG = slice(9, 12)
DBA = slice(12, 15)
DE = slice(15, 18)
DBP = 18
DBM = slice(19, 22)
ERROR_STATE_SLICES: dict[str, slice] = {
    "position": DP,
    "velocity": DV,
    "attitude": DTH,
    "gyro_bias": DBG,
    "accel_bias": DBA,
    "gnss_error": DE,
    "baro_offset": slice(DBP, DBP + 1),
    "mag_bias": DBM,
}

# Nominal-state layout (one flat array, so that a history entry is one copy).
_P = slice(0, 3)
_V = slice(3, 6)
_Q = slice(6, 10)
_BG = slice(10, 13)
_BA = slice(13, 16)
_E = slice(16, 19)
_BP = 19
_BM = slice(20, 23)
_N_NOMINAL = 23

# Measurement noise floor (variance) so that a noise-free sensor spec still gives an
# invertible innovation covariance: (1 mm)^2, (1 mm/s)^2, (1 mPa)^2, (1 nT)^2.
_R_FLOOR = 1e-6

_I3 = np.eye(3)
_I3.setflags(write=False)


class InitialEstimate(Protocol):
    """What the filter starts from: a :class:`TruthSample` or a :class:`VehicleState`."""

    @property
    def time_s(self) -> float: ...
    @property
    def position_ned_m(self) -> Vector: ...
    @property
    def velocity_ned_m_s(self) -> Vector: ...
    @property
    def attitude(self) -> Vector: ...


@dataclasses.dataclass(frozen=True)
class InitialSigmas:
    """One-sigma uncertainty of the initial estimate, per axis. ``None`` takes the sensor spec's
    value: the constant-bias sigmas for the IMU and magnetometer biases, the GNSS error's
    stationary sigma (horizontal, vertical) for ``e``."""

    position_m: float = 0.1  # the vehicle stands at a surveyed spot
    velocity_m_s: float = 0.1
    attitude_rad: float = math.radians(2.0)
    gyro_bias_rad_s: float | None = None
    accel_bias_m_s2: float | None = None
    baro_offset_pa: float = 10.0  # ~0.8 m of pressure altitude at sea level
    mag_bias_ut: float | None = None


def _skew(w: Vector) -> Matrix:
    """[w x], so that ``_skew(a) @ b == cross(a, b)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rotation_matrix(phi: Vector) -> Matrix:
    """Rodrigues: exp([phi x]), the rotation by ``|phi|`` about ``phi`` (the Rodrigues formula, Sola 2017
    Sec. 2)."""
    angle = math.sqrt(float(phi @ phi))
    K = _skew(phi)
    if angle < 1e-8:
        return _I3 + K + 0.5 * K @ K
    return _I3 + (math.sin(angle) / angle) * K + ((1.0 - math.cos(angle)) / angle**2) * (K @ K)


def _body_to_ned(q: Vector) -> Matrix:
    """C = A(q)^T, body -> NED (:func:`tailsitter.quaternion.attitude_matrix` transposed,
    Shuster 1993, "A survey of attitude representations"), written out in floats: it runs at
    every IMU sample."""
    x, y, z, w = q.tolist()
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return np.array(
        [
            [1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)],
            [2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)],
            [2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)],
        ]
    )


def _small_rotation(phi: Vector) -> Vector:
    """The scalar-last quaternion of the rotation vector ``phi`` (rad): the quaternion
    exponential ``(sin(|phi|/2) phi/|phi|, cos(|phi|/2))`` (Sola 2017 Sec. 2-4)."""
    angle = math.sqrt(float(phi @ phi))
    out = np.empty(4)
    if angle < 1e-8:
        out[:3] = 0.5 * phi
        out[3] = 1.0
        return out / math.sqrt(float(out @ out))
    out[:3] = (math.sin(0.5 * angle) / angle) * phi
    out[3] = math.cos(0.5 * angle)
    return out


def rotation_vector(q: Vector) -> Vector:
    """The rotation vector (rad) of a unit quaternion, the shortest of the two (Sola 2017
    Sec. 2-4, the quaternion logarithm times two)."""
    a = -q if q[3] < 0.0 else q
    s = math.sqrt(float(a[:3] @ a[:3]))
    if s < 1e-12:
        return 2.0 * a[:3]
    return (2.0 * math.atan2(s, float(a[3])) / s) * a[:3]


def attitude_error(estimate: Vector, truth: Vector) -> Vector:
    """The filter's attitude error (rad, body axes): ``dtheta`` with
    ``truth = compose(exp(dtheta), estimate)``, i.e. Hamilton ``dq = estimate^-1 * truth``."""
    return rotation_vector(quat.compose(truth, quat.conjugate(estimate)))


def isa_slope_pa_per_m(altitude_m: float, origin_pressure_pa: float) -> float:
    """dp/dh (Pa/m, negative) of the barometer model's ISA troposphere
    ``p = p0 (1 - K h)^N`` (:func:`tailsitter.sensors.barometer.isa_pressure_pa`, ICAO Doc
    7488): ``-p0 N K (1 - K h)^(N-1)``, about -12.0 Pa/m at sea level."""
    base = max(1.0 - ISA_LAPSE_PER_M * altitude_m, 0.0)  # as isa_pressure_pa: 0 above its top
    return -origin_pressure_pa * ISA_EXPONENT * ISA_LAPSE_PER_M * float(base ** (ISA_EXPONENT - 1.0))


@dataclasses.dataclass
class _Tick:
    """One control tick of the history: the measurements applied there and the posterior."""

    time_s: float
    imu: ImuReading | None
    gnss: list[GnssReading]
    barometer: BarometerReading | None
    magnetometer: MagnetometerReading | None
    x: Vector
    P: Matrix
    last_gyro: Vector | None
    filter_time_s: float


class InsEkf:
    """Error-state EKF (Sola 2017 Sec. 6-7): propagate the nominal state with each IMU reading,
    the error covariance with the linearised error dynamics, fuse measurements, inject the
    error into the nominal state and reset it.

    ``spec`` is the sensor model the filter is tuned to (its noise densities, bias sigmas, GNSS
    error process, barometer drift, magnetometer field); ``gravity_m_s2`` the gravity the
    accelerometer's specific force is taken against (NED (0, 0, +g)); ``control_rate_hz`` the
    rate :meth:`update` is called at (the history is kept in ticks of it). Deterministic: no
    random numbers.
    """

    def __init__(
        self,
        spec: SensorSuiteSpec,
        *,
        gravity_m_s2: float,
        control_rate_hz: float,
        initial: InitialEstimate,
        sigmas: InitialSigmas | None = None,
    ) -> None:
        spec.check_rates(control_rate_hz)
        self.spec = spec
        self.gravity_m_s2 = float(gravity_m_s2)
        self.control_rate_hz = float(control_rate_hz)
        self.sigmas = sigmas if sigmas is not None else InitialSigmas()
        self._initial_time_s = float(initial.time_s)
        self._initial_x = np.zeros(_N_NOMINAL)
        self._initial_x[_P] = initial.position_ned_m
        self._initial_x[_V] = initial.velocity_ned_m_s
        self._initial_x[_Q] = quat.normalize(initial.attitude)
        self._g_ned = np.array([0.0, 0.0, self.gravity_m_s2])
        self._m_ned = np.array(spec.magnetometer.field_ned_ut, dtype=float)
        gnss = spec.gnss
        self._gm_sigma = np.array([gnss.horizontal_sigma_m, gnss.horizontal_sigma_m, gnss.vertical_sigma_m])
        ticks = round(gnss.latency_s * control_rate_hz)
        # The latency, the GNSS period and a margin: a fix can always find its tick.
        self._history_len = ticks + round(control_rate_hz / gnss.rate_hz) + 3
        self._tick_tolerance_s = 0.5 / control_rate_hz
        self._P0 = np.diag(self._initial_variances())
        self._eye = np.eye(N_ERROR)
        self._diag = np.diag_indices(N_ERROR)
        self._template: tuple[float, Matrix, Vector, float] | None = None
        self.reset()

    def _initial_variances(self) -> Vector:
        s = self.sigmas
        imu = self.spec.imu
        bg = imu.gyro_bias_sigma_rad_s if s.gyro_bias_rad_s is None else s.gyro_bias_rad_s
        ba = imu.accel_bias_sigma_m_s2 if s.accel_bias_m_s2 is None else s.accel_bias_m_s2
        bm = self.spec.magnetometer.bias_sigma_ut if s.mag_bias_ut is None else s.mag_bias_ut
        var = np.empty(N_ERROR)
        var[DP] = s.position_m**2
        var[DV] = s.velocity_m_s**2
        var[DTH] = s.attitude_rad**2
        var[DBG] = bg**2
        var[DBA] = ba**2
        var[DE] = self._gm_sigma**2
        var[DBP] = s.baro_offset_pa**2
        var[DBM] = bm**2
        # A zero sigma is a state known exactly; keep P positive definite all the same.
        return np.maximum(var, 1e-18)

    def reset(self) -> None:
        """Back to the initial estimate and covariance; forget the history."""
        self._time_s = self._initial_time_s
        self._x = self._initial_x.copy()
        self._P = self._P0.copy()
        self._last_gyro: Vector | None = None
        self._history: collections.deque[_Tick] = collections.deque(maxlen=self._history_len)

    # ----------------------------------------------------------------- the public estimate

    @property
    def time_s(self) -> float:
        """The time of the last IMU reading propagated to (s)."""
        return self._time_s

    @property
    def position_ned_m(self) -> Vector:
        return self._x[_P].copy()

    @property
    def velocity_ned_m_s(self) -> Vector:
        return self._x[_V].copy()

    @property
    def attitude(self) -> Vector:
        """The scalar-last quaternion of the body relative to NED."""
        return self._x[_Q].copy()

    @property
    def gyro_bias_rad_s(self) -> Vector:
        return self._x[_BG].copy()

    @property
    def accel_bias_m_s2(self) -> Vector:
        return self._x[_BA].copy()

    @property
    def gnss_error_m(self) -> Vector:
        """The estimated GNSS position error (m, NED): what the fixes read minus the truth."""
        return self._x[_E].copy()

    @property
    def baro_offset_pa(self) -> float:
        return float(self._x[_BP])

    @property
    def mag_bias_ut(self) -> Vector:
        return self._x[_BM].copy()

    @property
    def body_rates_rad_s(self) -> Vector:
        """The last gyro reading less the gyro-bias estimate (rad/s, FRD); zero before any."""
        if self._last_gyro is None:
            return np.zeros(3)
        return self._last_gyro - self._x[_BG]

    @property
    def covariance(self) -> Matrix:
        """The error-state covariance (22 x 22, the order of ``ERROR_STATE_SLICES``)."""
        return self._P.copy()

    def error_state(self, truth: TruthSample) -> Vector:
        """(dp, dv, dtheta): truth minus estimate in position (m), velocity (m/s) and the local
        attitude error (rad, body axes; ``truth = compose(exp(dtheta), estimate)``), in the
        order and convention of the first nine rows of :attr:`covariance`."""
        out = np.empty(9)
        out[0:3] = np.asarray(truth.position_ned_m, dtype=float) - self._x[_P]
        out[3:6] = np.asarray(truth.velocity_ned_m_s, dtype=float) - self._x[_V]
        out[6:9] = attitude_error(self._x[_Q], np.asarray(truth.attitude, dtype=float))
        return out

    def telemetry(self) -> dict[str, float]:
        """The estimate as columns with units: position (m) and velocity (m/s) NED, the
        quaternion ``est_q1..est_q4`` (scalar last), the gyro (rad/s) and accelerometer
        (m/s^2) biases, and the one-sigma of position (m) and attitude (deg, body axes)."""
        x = self._x
        sd = np.sqrt(np.diag(self._P))
        out: dict[str, float] = {}
        for i, axis in enumerate(("north", "east", "down")):
            out[f"est_{axis}_m"] = float(x[_P][i])
        for i, axis in enumerate(("north", "east", "down")):
            out[f"est_v{axis[0]}_m_s"] = float(x[_V][i])
        for i in range(4):
            out[f"est_q{i + 1}"] = float(x[_Q][i])
        for i, axis in enumerate("xyz"):
            out[f"est_gyro_bias_{axis}_rad_s"] = float(x[_BG][i])
        for i, axis in enumerate("xyz"):
            out[f"est_accel_bias_{axis}_m_s2"] = float(x[_BA][i])
        for i, axis in enumerate(("north", "east", "down")):
            out[f"est_sigma_{axis}_m"] = float(sd[DP][i])
        for i, axis in enumerate("xyz"):
            out[f"est_sigma_attitude_{axis}_deg"] = math.degrees(float(sd[DTH][i]))
        return out

    # ----------------------------------------------------------------- the filter

    def update(self, readings: Readings) -> None:
        """Fuse one control tick's readings: propagate with the IMU, fuse the GNSS fix at its
        ``valid_at_s`` (rewinding and replaying if it is old), then the barometer and the
        magnetometer. A tick with no readings changes nothing."""
        stamps = [
            r.time_s
            for r in (readings.imu, readings.gnss, readings.barometer, readings.magnetometer)
            if r is not None
        ]
        if not stamps:
            return
        delayed: list[GnssReading] = []
        now: list[GnssReading] = []
        if readings.gnss is not None:
            if readings.gnss.valid_at_s < max(stamps) - self._tick_tolerance_s:
                delayed.append(readings.gnss)
            else:
                now.append(readings.gnss)
        for fix in delayed:
            self._fuse_delayed(fix)
        tick = _Tick(
            time_s=max(stamps),
            imu=readings.imu,
            gnss=now,
            barometer=readings.barometer,
            magnetometer=readings.magnetometer,
            x=self._x,
            P=self._P,
            last_gyro=self._last_gyro,
            filter_time_s=self._time_s,
        )
        self._apply(tick)
        self._history.append(tick)

    def _apply(self, tick: _Tick) -> None:
        """Propagate with the tick's IMU reading and fuse its measurements, from the current
        state; store the posterior in the tick."""
        if tick.imu is not None:
            self._propagate(tick.imu)
        if tick.barometer is not None:
            self._update_barometer(tick.barometer)
        if tick.magnetometer is not None:
            self._update_magnetometer(tick.magnetometer)
        # GNSS last: the order a delayed fix is fused in at its tick (after that tick's other
        # measurements), so that a late fix and an on-time one give the same numbers.
        for fix in tick.gnss:
            self._update_gnss(fix)
        tick.x = self._x.copy()
        tick.P = self._P.copy()
        tick.last_gyro = self._last_gyro
        tick.filter_time_s = self._time_s

    def _fuse_delayed(self, fix: GnssReading) -> None:
        """Rewind to the tick the fix describes, fuse it there, replay the later ticks.
        A fix older than the history (before the filter started) is dropped."""
        history = self._history
        index = -1
        for i in range(len(history) - 1, -1, -1):
            if history[i].time_s <= fix.valid_at_s + self._tick_tolerance_s:
                index = i
                break
        if index < 0 or fix.valid_at_s - history[index].time_s > 1.0 / self.control_rate_hz + 1e-9:
            return
        anchor = history[index]
        self._x = anchor.x.copy()
        self._P = anchor.P.copy()
        self._last_gyro = anchor.last_gyro
        self._time_s = anchor.filter_time_s
        self._update_gnss(fix)
        anchor.gnss.append(fix)
        anchor.x = self._x.copy()
        anchor.P = self._P.copy()
        for i in range(index + 1, len(history)):
            self._apply(history[i])

    def _propagate(self, imu: ImuReading) -> None:
        """Nominal and error-covariance propagation over one IMU period.

        Nominal (Sola 2017 Sec. 5.4, first order in dt): the body rate ``w = w_m - b_g`` (the
        mean of this and the previous gyro reading, trapezoidal), ``q <- compose(exp(w dt), q)``;
        the acceleration ``a = C(q) (f_m - b_a) + g_ned`` with the end-of-period attitude (the
        accelerometer reads the period's mean acceleration rotated with the attitude at the
        tick, :class:`TruthSample`); ``p <- p + v dt + a dt^2 / 2``, ``v <- v + a dt``.
        The GNSS error decays by ``exp(-dt/tau)`` (Gauss-Markov), the other biases are held.

        Error transition (Sola 2017 Sec. 5.3-5.4): ``dp += dv dt``,
        ``dv += (-C [f x] dtheta - C db_a) dt``, ``dtheta <- exp(-[w x] dt) dtheta - db_g dt``,
        ``de <- exp(-dt/tau) de``. Process noise (Sola 2017 Sec. 5.4, with the spec's one-sided
        densities): ``sigma_a^2 dt`` into dv and ``sigma_g^2 dt`` into dtheta (white noise
        integrated over dt; isotropic, so the rotation into NED does not change it),
        ``rw^2 dt`` into the IMU biases, ``drift^2 dt`` (Pa^2) into the barometer offset and the
        Gauss-Markov process's exact discrete variance ``sigma^2 (1 - exp(-2 dt/tau))``
        (Gelb 1974, "Applied Optimal Estimation", Table 3.8-1, as the GNSS model) into ``de``.
        """
        x = self._x
        dt = float(imu.time_s) - self._time_s
        gyro = np.asarray(imu.gyro_rad_s, dtype=float)
        mean_gyro = gyro if self._last_gyro is None else 0.5 * (gyro + self._last_gyro)
        self._last_gyro = gyro.copy()
        self._time_s = float(imu.time_s)
        if dt <= 0.0:
            return
        w = mean_gyro - x[_BG]
        f = np.asarray(imu.accel_m_s2, dtype=float) - x[_BA]
        dphi = w * dt
        q = quat.compose(_small_rotation(dphi), x[_Q])
        q /= math.sqrt(float(q @ q))
        x[_Q] = q
        C = _body_to_ned(q)
        a = C @ f + self._g_ned
        x[_P] += x[_V] * dt + 0.5 * dt * dt * a
        x[_V] += a * dt
        F, q_diag, decay = self._transition_template(dt)
        x[_E] *= decay
        F = F.copy()
        F[DV, DTH] = -dt * (C @ _skew(f))
        F[DV, DBA] = -dt * C
        F[DTH, DTH] = _rotation_matrix(-dphi)
        P = F @ self._P @ F.T
        P[self._diag] += q_diag
        self._P = 0.5 * (P + P.T)

    def _transition_template(self, dt: float) -> tuple[Matrix, Vector, float]:
        """The parts of the error transition and process noise that depend on dt only (cached
        for the last dt: the IMU period, bar the first step)."""
        cached = self._template
        if cached is not None and abs(cached[0] - dt) <= 1e-9 * dt:
            return cached[1], cached[2], cached[3]
        decay = math.exp(-dt / self.spec.gnss.correlation_time_s)
        F = np.eye(N_ERROR)
        F[DP, DV] = dt * np.eye(3)
        F[DTH, DBG] = -dt * np.eye(3)
        F[DE, DE] = decay * np.eye(3)
        imu_spec = self.spec.imu
        q_diag = np.zeros(N_ERROR)
        q_diag[DV] = imu_spec.accel_noise_density_m_s2_rt_hz**2 * dt
        q_diag[DTH] = imu_spec.gyro_noise_density_rad_s_rt_hz**2 * dt
        q_diag[DBG] = imu_spec.gyro_bias_random_walk_rad_s2_rt_hz**2 * dt
        q_diag[DBA] = imu_spec.accel_bias_random_walk_m_s3_rt_hz**2 * dt
        # Gauss-Markov exact discretisation: sigma^2 (1 - exp(-2 dt / tau)).
        q_diag[DE] = self._gm_sigma**2 * -math.expm1(-2.0 * dt / self.spec.gnss.correlation_time_s)
        q_diag[DBP] = self.spec.barometer.drift_random_walk_pa_rt_s**2 * dt
        self._template = (dt, F, q_diag, decay)
        return F, q_diag, decay

    def _correct(self, residual: Vector, H: Matrix, R: Matrix) -> None:
        """Kalman update in Joseph form, ``P = (I - K H) P (I - K H)^T + K R K^T`` (Groves 2013
        Ch. 3; Bucy & Joseph 1968), symmetrised; the error injected into the nominal state and
        the covariance reset for the attitude, ``G = I - [dtheta/2 x]`` (Sola 2017 Sec. 6.2-6.3)."""
        P = self._P
        PHt = P @ H.T
        S = H @ PHt + R
        K = np.linalg.solve(S, PHt.T).T
        dx = K @ residual
        IKH = self._eye - K @ H
        P = IKH @ P @ IKH.T + K @ R @ K.T
        x = self._x
        x[_P] += dx[DP]
        x[_V] += dx[DV]
        q = quat.compose(_small_rotation(dx[DTH]), x[_Q])
        x[_Q] = q / math.sqrt(float(q @ q))
        x[_BG] += dx[DBG]
        x[_BA] += dx[DBA]
        x[_E] += dx[DE]
        x[_BP] += dx[DBP]
        x[_BM] += dx[DBM]
        G = _I3 - _skew(0.5 * dx[DTH])
        P[DTH, :] = G @ P[DTH, :]
        P[:, DTH] = P[:, DTH] @ G.T
        self._P = 0.5 * (P + P.T)

    def _update_gnss(self, fix: GnssReading) -> None:
        """Position ``z_p = p + e + n_p`` (the Gauss-Markov error state plus white noise) and
        velocity ``z_v = v + n_v`` (Groves 2013 Ch. 14, loosely coupled, no lever arm)."""
        gnss = self.spec.gnss
        x = self._x
        residual = np.concatenate(
            (
                np.asarray(fix.position_ned_m, dtype=float) - x[_P] - x[_E],
                np.asarray(fix.velocity_ned_m_s, dtype=float) - x[_V],
            )
        )
        H = np.zeros((6, N_ERROR))
        H[0:3, DP] = _I3
        H[0:3, DE] = _I3
        H[3:6, DV] = _I3
        r = np.empty(6)
        r[0:3] = max(gnss.position_white_sigma_m**2, _R_FLOOR)
        r[3:6] = max(gnss.velocity_sigma_m_s**2, _R_FLOOR)
        self._correct(residual, H, np.diag(r))

    def _update_barometer(self, reading: BarometerReading) -> None:
        """Static pressure ``z = p_ISA(-p_down) + b_p + n`` (Pa), linearised at the estimate:
        ``dz/d(p_down) = -dp_ISA/dh`` (:func:`isa_slope_pa_per_m`)."""
        baro = self.spec.barometer
        x = self._x
        altitude = -float(x[_P][2])
        predicted = isa_pressure_pa(altitude, baro.origin_pressure_pa) + float(x[_BP])
        H = np.zeros((1, N_ERROR))
        H[0, 2] = -isa_slope_pa_per_m(altitude, baro.origin_pressure_pa)
        H[0, DBP] = 1.0
        R = np.array([[max(baro.noise_sigma_pa**2, _R_FLOOR)]])
        self._correct(np.array([reading.pressure_pa - predicted]), H, R)

    def _update_magnetometer(self, reading: MagnetometerReading) -> None:
        """Body field ``z = A(q) m_ned + b_m + n`` (uT). With the local attitude error,
        ``A(q_true) = (I - [dtheta x]) A(q)``, so ``dz/d(dtheta) = [(A m_ned) x]`` (Markley &
        Crassidis 2014, "Fundamentals of Spacecraft Attitude Determination and Control", Ch. 6,
        the multiplicative EKF's reference-vector measurement)."""
        x = self._x
        m_body = _body_to_ned(x[_Q]).T @ self._m_ned
        residual = np.asarray(reading.field_body_ut, dtype=float) - m_body - x[_BM]
        H = np.zeros((3, N_ERROR))
        H[:, DTH] = _skew(m_body)
        H[:, DBM] = _I3
        R = max(self.spec.magnetometer.noise_sigma_ut**2, _R_FLOOR) * _I3
        self._correct(residual, H, R)
