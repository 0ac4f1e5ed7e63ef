"""The wind models against their definitions (MIL-F-8785C): Dryden's intensities and scale
lengths, its variance, spectrum and autocorrelation from long seeded records, determinism;
the 1-cosine gust and the shear profiles by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailsitter.wind import (
    FT,
    DrydenParameters,
    DrydenTurbulence,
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
