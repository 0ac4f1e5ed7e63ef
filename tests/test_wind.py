"""The wind models against their definitions (MIL-F-8785C): Dryden's intensities and scale
lengths, its variance, spectrum and autocorrelation from long seeded records, determinism;
the 1-cosine gust and the shear profiles by hand."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tailsitter.params import VehicleParams
from tailsitter.plant.simulator import Simulator
from tailsitter.seeding import stream
from tailsitter.state import Command, InitialState
from tailsitter.wind import (
    FT,
    DrydenParameters,
    DrydenTurbulence,
    Gust,
    WindField,
    WindSampler,
    dryden,
    log_profile,
    one_cosine_gust,
    power_profile,
)

# A record long against its scale lengths: 10 ft up (L_u = 23 m, L_w = 3.05 m) at 20 m/s,
# T_u = 1.15 s and T_w = 0.15 s, sampled at 50 Hz for 4000 s (3500 T_u, 26000 T_w).
AIRSPEED, ALTITUDE, W6, DT, DURATION = 20.0, 10.0 * FT, 10.0, 0.02, 4000.0


@pytest.fixture(scope="module")
def record() -> tuple[np.ndarray, np.ndarray]:
    return dryden(DURATION, DT, airspeed_m_s=AIRSPEED, altitude_m=ALTITUDE, wind_6m_m_s=W6, seed=11)


def test_low_altitude_parameters_by_hand() -> None:
    """At 10 ft: L_w = 10 ft, L_u = 10 / 0.185230^1.2 = 75.64 ft, sigma_w = 0.1 W20,
    sigma_u = sigma_w / 0.185230^0.4 = 1.963 sigma_w. At 1000 ft the model is isotropic
    (0.177 + 0.823 = 1): every sigma equal, every L = 1000 ft, where it meets the standard's
    medium-altitude model."""
    p = DrydenParameters.low_altitude(10.0 * FT, W6)
    assert p.length_w == pytest.approx(10.0 * FT, rel=1e-12)
    assert p.length_u == pytest.approx(75.64 * FT, rel=1e-4)
    assert p.length_v == p.length_u
    assert p.sigma_w == pytest.approx(1.0, rel=1e-12)
    assert p.sigma_u == pytest.approx(1.963, rel=1e-3)
    top = DrydenParameters.low_altitude(1000.0 * FT, W6)
    assert (top.sigma_u, top.sigma_v) == pytest.approx((top.sigma_w, top.sigma_w), rel=1e-12)
    assert (top.length_u, top.length_w) == pytest.approx((1000.0 * FT, 1000.0 * FT), rel=1e-12)
    # Clamped to the model's range: 1 m up is 10 ft up.
    assert DrydenParameters.low_altitude(1.0, W6) == p


def test_the_variances_are_sigma_squared(record: tuple[np.ndarray, np.ndarray]) -> None:
    """The sample variance of a correlated record of length D has a relative standard
    deviation sqrt(2 int rho^2 / D): int rho^2 over all lags is T for u (exp(-|tau|/T)) and
    0.625 T for v and w ((1 - |tau|/2T) exp(-|tau|/T)); within 4 of them."""
    _, x = record
    p = DrydenParameters.low_altitude(ALTITUDE, W6)
    for i, (sigma, length, spread) in enumerate(
        ((p.sigma_u, p.length_u, 1.0), (p.sigma_v, p.length_v, 0.625), (p.sigma_w, p.length_w, 0.625))
    ):
        tolerance = 4.0 * math.sqrt(2.0 * spread * length / AIRSPEED / DURATION)
        assert float(np.var(x[:, i])) == pytest.approx(sigma**2, rel=tolerance)


def _psd(x: np.ndarray, segment: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD per Hz, averaged periodograms of Hann-windowed, half-overlapping segments."""
    window = np.hanning(segment)
    scale = 1.0 / (np.sum(window**2) / DT)
    starts = range(0, len(x) - segment + 1, segment // 2)
    spectra = [
        np.abs(np.fft.rfft(window * (x[s : s + segment] - x[s : s + segment].mean()))) ** 2 for s in starts
    ]
    psd = 2.0 * scale * np.mean(spectra, axis=0)
    return np.fft.rfftfreq(segment, DT), psd


def test_the_spectra_are_drydens(record: tuple[np.ndarray, np.ndarray]) -> None:
    """One-sided PSD per Hz, P(f) = 2 |H(i 2 pi f)|^2: u, 2 sigma^2 2T / (1 + (wT)^2); v, w,
    2 sigma^2 T (1 + 3 (wT)^2) / (1 + (wT)^2)^2. Over 0.25-2.25 Hz (well below the 25 Hz
    Nyquist, where the sampling folds in less than 1%), in 0.25 Hz bands: each averages 20
    bins of ~100 half-overlapping Hann segments, a scatter near 3%, so that the largest of the
    24 band errors is near 8% (seen 4-9% over three seeds): within 15% in every band."""
    _, x = record
    p = DrydenParameters.low_altitude(ALTITUDE, W6)
    for i, (sigma, length) in enumerate(
        ((p.sigma_u, p.length_u), (p.sigma_v, p.length_v), (p.sigma_w, p.length_w))
    ):
        freq, psd = _psd(x[:, i], 4096)
        t = length / AIRSPEED
        wt = 2.0 * math.pi * freq * t
        if i == 0:
            model = 2.0 * sigma**2 * 2.0 * t / (1.0 + wt**2)
        else:
            model = 2.0 * sigma**2 * t * (1.0 + 3.0 * wt**2) / (1.0 + wt**2) ** 2
        for lo in np.arange(0.25, 2.25, 0.25):
            band = (freq >= lo) & (freq < lo + 0.25)
            assert float(psd[band].mean()) == pytest.approx(float(model[band].mean()), rel=0.15), (i, lo)


def test_the_autocorrelation_at_one_scale_length(record: tuple[np.ndarray, np.ndarray]) -> None:
    """rho(L/V) = exp(-1) = 0.368 for u, (1 - 1/2) exp(-1) = 0.184 for v and w (at the nearest
    sampled lag, the formula taken there); the estimate's scatter is about 1 / sqrt(D / T)
    (1.7% for u): within 0.06."""
    _, x = record
    p = DrydenParameters.low_altitude(ALTITUDE, W6)
    for i, length in enumerate((p.length_u, p.length_v, p.length_w)):
        t = length / AIRSPEED
        lag = round(t / DT)
        xi = lag * DT / t
        expected = math.exp(-xi) if i == 0 else (1.0 - xi / 2.0) * math.exp(-xi)
        series = x[:, i] - x[:, i].mean()
        rho = float(np.dot(series[:-lag], series[lag:]) / np.dot(series, series))
        assert rho == pytest.approx(expected, abs=0.06), i


def test_same_seed_same_series_other_seeds_uncorrelated() -> None:
    """Bit-identical for a seed; for two seeds the correlation of the u series is within 4 of
    its scatter 1 / sqrt(D / 2T)."""
    kwargs = {"airspeed_m_s": AIRSPEED, "altitude_m": ALTITUDE, "wind_6m_m_s": W6}
    a = dryden(600.0, DT, seed=3, **kwargs)[1]
    b = dryden(600.0, DT, seed=3, **kwargs)[1]
    c = dryden(600.0, DT, seed=4, **kwargs)[1]
    assert np.array_equal(a, b)
    t_u = DrydenParameters.low_altitude(ALTITUDE, W6).length_u / AIRSPEED
    for i in range(3):
        r = float(np.corrcoef(a[:, i], c[:, i])[0, 1])
        assert abs(r) < 4.0 / math.sqrt(600.0 / (2.0 * t_u))


def test_the_generator_steps_as_the_record() -> None:
    """dryden() is the generator stepped: the same numbers."""
    p = DrydenParameters.low_altitude(ALTITUDE, W6)
    gen = DrydenTurbulence(p, AIRSPEED, DT, seed=5)
    first = [gen.current(), *(gen.step() for _ in range(9))]
    _, x = dryden(9 * DT, DT, airspeed_m_s=AIRSPEED, altitude_m=ALTITUDE, wind_6m_m_s=W6, seed=5)
    assert np.array_equal(np.array(first), x)


def test_one_cosine_gust_by_hand() -> None:
    """0 before, half the amplitude at half its length, the amplitude from its length on."""
    assert one_cosine_gust(-1.0, 4.0, 30.0) == 0.0
    assert one_cosine_gust(15.0, 4.0, 30.0) == pytest.approx(2.0, rel=1e-12)
    assert one_cosine_gust(7.5, 4.0, 30.0) == pytest.approx(2.0 * (1.0 - math.sqrt(0.5)), rel=1e-12)
    assert one_cosine_gust(45.0, 4.0, 30.0) == 4.0
    with pytest.raises(ValueError, match="length"):
        one_cosine_gust(1.0, 4.0, 0.0)


def test_shear_profiles_by_hand() -> None:
    """Log: the reference wind at 20 ft, ln 2 / ln(20/0.15 ft) of it at 0.3 ft; power 1/7:
    2^(1/7) = 1.104 at twice the reference height; both 0 at the ground."""
    z0 = 0.15 * FT
    assert log_profile(20.0 * FT, 5.0, roughness_m=z0) == pytest.approx(5.0, rel=1e-12)
    assert log_profile(0.3 * FT, 5.0, roughness_m=z0) == pytest.approx(
        5.0 * math.log(2.0) / math.log(20.0 / 0.15)
    )
    assert log_profile(0.1 * FT, 5.0, roughness_m=z0) == 0.0
    assert power_profile(20.0, 5.0) == pytest.approx(5.0 * 2.0 ** (1.0 / 7.0), rel=1e-12)
    assert power_profile(0.0, 5.0) == 0.0


def test_short_steps_against_long_scale_times_stay_exact() -> None:
    """Near hover the scale time L / V is long against a physics step (300 m up, 1 m/s,
    1 ms: h / T = 3e-6), where the step covariance's closed form cancels to nothing. Its
    integrals by hand to leading order, int_0^x t e^-t = x^2/2 and int_0^x t^2 e^-t = x^3/3,
    give the covariance [[h, h^2/2T], [h^2/2T, h^3/3T^2]] / T^2; the generator's, to 1e-6."""
    from tailsitter.wind import _SecondOrder

    t, h = 300.0, 1e-3
    filt = _SecondOrder(1.0, t, h, np.random.default_rng(0))
    q = filt._chol @ filt._chol.T
    expected = np.array([[h, h * h / (2 * t)], [h * h / (2 * t), h**3 / (3 * t * t)]]) / t**2
    assert np.allclose(q, expected, rtol=1e-5, atol=0.0)
    p = DrydenParameters.low_altitude(300.0, 5.0)
    x = dryden(2.0, 1e-3, airspeed_m_s=0.5, altitude_m=300.0, wind_6m_m_s=5.0, seed=1)[1]
    assert np.all(np.isfinite(x))
    assert p.length_w / 0.5 == pytest.approx(600.0)  # a scale time of ten minutes: the case in point


# --- The wind field of a run (WindField, WindSampler) and the simulator blowing it -----------


def test_a_gust_rises_holds_and_dies_away_by_hand() -> None:
    """10 m long, met at 5 m/s from t = 2 s: half-way (x = 5 m) at 3 s, full from 4 s, held
    1 s, then falling half-way at 6 s and gone from 7 s; with no hold given, it stays."""
    gust = Gust(
        start_s=2.0, velocity_ned_m_s=(3.0, 0.0, 0.0), length_m=10.0, penetration_speed_m_s=5.0, hold_s=1.0
    )
    assert [gust.scale(t) for t in (1.9, 3.0, 4.0, 4.5, 5.0, 6.0, 7.0, 9.0)] == pytest.approx(
        [0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0], abs=1e-12
    )
    assert gust.scale(2.5) == pytest.approx(0.5 * (1.0 - math.cos(math.pi * 2.5 / 10.0)), rel=1e-12)
    stays = dataclasses.replace(gust, hold_s=math.inf)
    assert stays.scale(100.0) == 1.0


def test_the_mean_wind_blows_from_its_azimuth_with_its_shear() -> None:
    """From the north (0 deg) it blows south; from the east (90 deg), west. Log shear: the
    given speed at 6.096 m (20 ft), ln(h / z0) / ln(20 ft / z0) elsewhere; power 1/7 likewise."""
    north = WindField(speed_6m_m_s=2.0, from_deg=0.0)
    assert north.mean_ned_m_s(50.0) == pytest.approx([-2.0, 0.0, 0.0], abs=1e-15)
    east = WindField(speed_6m_m_s=2.0, from_deg=90.0, profile="log")
    assert east.mean_ned_m_s(6.096) == pytest.approx([0.0, -2.0, 0.0], abs=1e-12)
    z0 = 0.15 * FT
    assert east.mean_ned_m_s(12.0)[1] == pytest.approx(
        -2.0 * math.log(12.0 / z0) / math.log(6.096 / z0), rel=1e-12
    )
    power = WindField(speed_6m_m_s=2.0, profile="power")
    assert power.mean_ned_m_s(12.192)[0] == pytest.approx(-2.0 * 2.0 ** (1.0 / 7.0), rel=1e-12)


def test_the_sampled_turbulence_is_drydens_along_the_mean_wind() -> None:
    """The sampler's air less the mean is the stand-alone generator's series on the same
    stream, (along, across, up) turned into NED (to 1e-14 m/s: the sampler adds the mean that
    the test takes away again, a rounding of a 3 m/s term); asked at 100 Hz or at
    20 Hz, the air at the common times is the same (it advances on its own step)."""
    field = WindField(speed_6m_m_s=3.0, from_deg=60.0, turbulence="dryden", turbulence_altitude_m=8.0)
    sampler = WindSampler(field, seed=4)
    slow = WindSampler(field, seed=4)
    generator = DrydenTurbulence(DrydenParameters.low_altitude(8.0, 3.0), 3.0, 0.01, stream(4, "wind.dryden"))
    toward = math.radians(240.0)
    along = np.array([math.cos(toward), math.sin(toward), 0.0])
    right = np.array([-math.sin(toward), math.cos(toward), 0.0])
    position = np.array([0.0, 0.0, -30.0])
    expected = [generator.current()]
    for _ in range(500):
        expected.append(generator.step())
    for k in range(501):
        gust = sampler.at(k * 0.01, position) - field.mean_ned_m_s(30.0)
        u, v, w = expected[k]
        assert gust == pytest.approx(u * along + v * right + np.array([0.0, 0.0, -w]), rel=0.0, abs=1e-14)
        if k % 5 == 0:
            assert slow.at(k * 0.01, position).tolist() == sampler.at(k * 0.01, position).tolist()


def test_the_turbulence_stream_is_its_own() -> None:
    """Same seed, same air; another seed, other air; and the stream is the seed's "wind.dryden"
    one, so nothing else drawn from the seed (initial state, sensors) can change it."""
    field = WindField(speed_6m_m_s=3.0, turbulence="dryden")
    p = np.zeros(3)
    runs = [[WindSampler(field, seed).at(t, p).tolist() for t in (0.0, 1.0, 2.0)] for seed in (1, 1, 2)]
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]
    assert stream(1, "wind.dryden").random() != stream(1, "sensors.imu").random()


def test_a_uniform_mean_wind_flies_as_the_steady_wind(pogo: VehicleParams) -> None:
    """3 m/s from the north with no shear is simulation.wind_ned_m_s = (-3, 0, 0): the same
    flight, bit for bit (one wind, two ways to say it)."""
    throttle = math.sqrt(pogo.weight_n / pogo.max_thrust_n)
    initial = InitialState(position_ned_m=(0.0, 0.0, -20.0), on_ground=False, throttle=throttle)
    steady = Simulator(pogo, aero="full", initial=initial, wind_ned_m_s=(-3.0, 0.0, 0.0))
    field = Simulator(pogo, aero="full", initial=initial, wind=WindField(speed_6m_m_s=3.0, from_deg=0.0))
    command = Command(throttle)
    for _ in range(50):
        a, b = steady.step(command, 10), field.step(command, 10)
    assert a.position_ned_m.tolist() == b.position_ned_m.tolist()
    assert a.attitude.tolist() == b.attitude.tolist()
    assert b.wind_ned_m_s.tolist() == [-3.0, 0.0, 0.0]


def test_a_gust_reaches_the_airframe_and_the_record_but_not_the_state(pogo: VehicleParams) -> None:
    """Before a gust from the east the vehicle hangs still; then the record (``air()``) has
    the gust's velocity at the time it is read, and the airframe drifts with it (westward:
    the air moves toward -east; in still air it stays put, and uncontrolled it soon tips
    over, so 0.5 s). The state's wind stays the steady one (none here): a gust is a
    disturbance the controllers do not measure."""
    throttle = math.sqrt(pogo.weight_n / pogo.max_thrust_n)
    initial = InitialState(position_ned_m=(0.0, 0.0, -20.0), on_ground=False, throttle=throttle)
    gust = Gust(start_s=0.2, velocity_ned_m_s=(0.0, -3.0, 0.0), length_m=1.0, penetration_speed_m_s=5.0)
    sim = Simulator(pogo, aero="full", initial=initial, wind=WindField(gusts=(gust,)))
    command = Command(throttle)
    sim.step(command, 100)  # t = 0.1 s
    assert sim.air() == {"wind_north_m_s": 0.0, "wind_east_m_s": 0.0, "wind_down_m_s": 0.0}
    for _ in range(4):
        state = sim.step(command, 100)  # to t = 0.5 s, the gust full from 0.4 s
    air = sim.air()
    assert [air["wind_north_m_s"], air["wind_east_m_s"], air["wind_down_m_s"]] == pytest.approx(
        [0.0, -3.0, 0.0], abs=1e-12
    )
    assert state.wind_ned_m_s.tolist() == [0.0, 0.0, 0.0]
    assert state.velocity_ned_m_s[1] < -0.1


def test_the_state_reports_the_steady_wind_at_its_height(pogo: VehicleParams) -> None:
    """In a sheared, turbulent wind the state carries the mean at the vehicle's height
    (log profile, by hand) and the record the turbulent air about it."""
    field = WindField(speed_6m_m_s=2.0, from_deg=0.0, profile="log", turbulence="dryden")
    initial = InitialState(position_ned_m=(0.0, 0.0, -12.0), on_ground=False)
    sim = Simulator(pogo, aero="full", initial=initial, wind=field)
    z0 = 0.15 * FT
    height = -float(sim.state().position_ned_m[2])
    mean = -2.0 * math.log(height / z0) / math.log(6.096 / z0)
    assert sim.state().wind_ned_m_s.tolist() == pytest.approx([mean, 0.0, 0.0], abs=1e-12)
    assert sim.air()["wind_north_m_s"] != pytest.approx(mean, abs=1e-6)  # the turbulence


def test_wind_without_a_freestream_is_refused(pogo: VehicleParams) -> None:
    with pytest.raises(ValueError, match="no freestream"):
        Simulator(pogo, aero="hover", wind=WindField(speed_6m_m_s=1.0))


def test_measured_wind_knowledge_reports_the_air_itself(pogo: VehicleParams) -> None:
    """wind_knowledge = "measured" (ideal air data): the state's wind is the air the
    aerodynamics blows, turbulence and gust included; "mean" leaves them out."""
    field = WindField(speed_6m_m_s=2.0, turbulence="dryden")
    initial = InitialState(position_ned_m=(0.0, 0.0, -10.0), on_ground=False)
    measured = Simulator(pogo, aero="full", initial=initial, wind=field, wind_knowledge="measured")
    mean = Simulator(pogo, aero="full", initial=initial, wind=field)
    for sim in (measured, mean):
        sim.step(Command(0.7), 50)
    air = measured.air()
    assert measured.state().wind_ned_m_s.tolist() == [
        air["wind_north_m_s"],
        air["wind_east_m_s"],
        air["wind_down_m_s"],
    ]
    assert mean.state().wind_ned_m_s.tolist() == [-2.0, 0.0, 0.0]
    assert mean.air() == air  # the same air, told differently


def test_reset_with_a_seed_starts_that_seeds_turbulence_and_keeps_it() -> None:
    """``reset(seed=s)`` (an environment's new episode) is a fresh sampler of seed ``s``, and
    a later ``reset()`` keeps ``s``; a sampler never given one replays its own seed's air bit
    for bit (the runner's flights). A negative seed is refused, as the stream refuses it."""
    field = WindField(speed_6m_m_s=3.0, turbulence="dryden")
    p = np.array([0.0, 0.0, -10.0])
    times = (0.0, 0.5, 1.0, 2.0)

    def air(sampler: WindSampler) -> list[list[float]]:
        return [sampler.at(t, p).tolist() for t in times]

    one, two = air(WindSampler(field, 1)), air(WindSampler(field, 2))
    assert one != two
    sampler = WindSampler(field, 1)
    assert air(sampler) == one
    sampler.reset()
    assert air(sampler) == one  # no seed: the same realisation again
    sampler.reset(seed=2)
    assert air(sampler) == two
    sampler.reset()
    assert air(sampler) == two  # the seed given last stays
    with pytest.raises(ValueError, match="wind seed must be >= 0"):
        sampler.reset(seed=-1)


def test_the_simulators_reset_reseeds_the_turbulence_only_when_asked(pogo: VehicleParams) -> None:
    """``Simulator.reset(initial, wind_seed=s)`` flies the air of a simulator built with
    ``seed=s``, bit for bit; ``reset(initial)`` replays the seed it has."""
    field = WindField(speed_6m_m_s=3.0, turbulence="dryden")
    throttle = math.sqrt(pogo.weight_n / pogo.max_thrust_n)
    initial = InitialState(position_ned_m=(0.0, 0.0, -20.0), on_ground=False, throttle=throttle)

    def flight(sim: Simulator) -> list[dict[str, float]]:
        out = []
        for _ in range(30):
            sim.step(Command(throttle), 10)
            out.append(sim.air())
        return out

    sim = Simulator(pogo, aero="full", initial=initial, wind=field, seed=1)
    first = flight(sim)
    sim.reset(initial)
    assert flight(sim) == first
    sim.reset(initial, wind_seed=2)
    other = flight(sim)
    assert other != first
    assert other == flight(Simulator(pogo, aero="full", initial=initial, wind=field, seed=2))
