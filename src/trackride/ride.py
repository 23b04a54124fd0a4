"""Ride-quality metrics: ISO 2631-1 weighting, absorbed power, the shock criterion.

All inputs are vertical accelerations in m/s^2 sampled at ``sample_hz`` [Hz].

* ISO 2631-1:1997 Annex A frequency weightings as the standard's analytic filters,
  W(s) = Hh(s) Hl(s) Ht(s) Hs(s):

      Hh = s^2 / (s^2 + w1 s / Q1 + w1^2)             band limit, high pass
      Hl = w2^2 / (s^2 + w2 s / Q2 + w2^2)            band limit, low pass
      Ht = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)   acceleration-velocity transition
      Hs = (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)   upward step (Wk only)

  with Q1 = Q2 = 1/sqrt(2); Wk: f1 0.4, f2 100, f3 = f4 12.5 Hz, Q4 0.63, f5 2.37 Hz,
  Q5 0.91, f6 3.35 Hz, Q6 0.91; Wd: f3 = f4 2.0 Hz, Q4 0.63, no Hs.
  Applied in the time domain by the bilinear transform (``scipy.signal``), whose
  frequency warping is (pi f / fs)^2 / 3: 2e-4 at 8 Hz for fs = 1 kHz;
* weighted RMS a_w, running RMS (1 s) and MTVV, VDV (fourth-power vibration dose
  value), crest factor (ISO 2631-1 Sects. 6.2-6.3);
* absorbed power after Pradko and Lee, in the form of the US Army ride-limit tools:
  H(s) = 14.5 s (s + 44) / ((s + 63)(s^2 + 24 s + 750)) on vertical acceleration in
  ft/s^2; absorbed power [W] = time mean of the filtered signal squared;
* the shock criterion: peak |acceleration| after a 30 Hz 4-pole (Butterworth, causal)
  low-pass, in g.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = [
    "AnalogFilter",
    "iso_weighting",
    "ABSORBED_POWER_FILTER",
    "weighted",
    "weighted_rms",
    "running_rms",
    "mtvv",
    "vdv",
    "crest_factor",
    "absorbed_power",
    "shock_peak_g",
    "ride_metrics",
    "G0",
    "FT",
]

#: Standard gravity [m/s^2] and the foot [m].
G0 = 9.80665
FT = 0.3048


@dataclass(frozen=True)
class AnalogFilter:
    """A continuous-time filter H(s) = num(s)/den(s), coefficients in descending powers of s."""

    num: tuple
    den: tuple
    name: str = ""

    def response(self, f_hz):
        """Complex frequency response H(j 2 pi f) at frequencies ``f_hz`` [Hz]."""
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def __mul__(self, other):
        return AnalogFilter(tuple(np.polymul(self.num, other.num)), tuple(np.polymul(self.den, other.den)), self.name or other.name)

    def sos(self, sample_hz):
        """Second-order sections of the bilinear-transformed filter at ``sample_hz`` [Hz]."""
        z, p, k = signal.tf2zpk(self.num, self.den)
        zd, pd, kd = signal.bilinear_zpk(z, p, k, fs=sample_hz)
        return signal.zpk2sos(zd, pd, kd)

    def apply(self, x, sample_hz):
        """Filter a signal (time domain, causal, zero initial state)."""
        return signal.sosfilt(self.sos(sample_hz), np.asarray(x, dtype=float))


def _second_order(num, w, q):
    return AnalogFilter(tuple(num), (1.0, w / q, w * w))


def iso_weighting(name: str) -> AnalogFilter:
    """ISO 2631-1 Annex A weighting ``"Wk"`` (vertical, seated/standing) or ``"Wd"`` (horizontal)."""
    tau = 2 * math.pi
    q12 = 1 / math.sqrt(2)
    if name == "Wk":
        f1, f2, f3, f4, q4, f5, q5, f6, q6 = 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91
    elif name == "Wd":
        f1, f2, f3, f4, q4 = 0.4, 100.0, 2.0, 2.0, 0.63
    else:
        raise ValueError(f"weighting = {name!r}: allowed values are Wk, Wd")
    w1, w2, w3, w4 = tau * f1, tau * f2, tau * f3, tau * f4
    hh = _second_order((1.0, 0.0, 0.0), w1, q12)
    hl = _second_order((w2 * w2,), w2, q12)
    # Ht = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2) = (w4^2/w3) (s + w3) / (s^2 + w4 s/Q4 + w4^2)
    ht = AnalogFilter((w4 * w4 / w3, w4 * w4), (1.0, w4 / q4, w4 * w4))
    out = hh * hl * ht
    if name == "Wk":
        w5, w6 = tau * f5, tau * f6
        out = out * AnalogFilter((1.0, w5 / q5, w5 * w5), (1.0, w6 / q6, w6 * w6))
    return AnalogFilter(out.num, out.den, name)


#: Pradko-Lee vertical absorbed-power filter, acceleration in ft/s^2 -> sqrt(W).
ABSORBED_POWER_FILTER = AnalogFilter(
    tuple(np.polymul([14.5], [1.0, 44.0, 0.0])), tuple(np.polymul([1.0, 63.0], [1.0, 24.0, 750.0])), "absorbed power"
)


def _check(x, sample_hz):
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"acceleration signal: need a 1-D array of at least 2 samples, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("acceleration signal: contains NaN or inf")
    if not (sample_hz > 0 and math.isfinite(sample_hz)):
        raise ValueError(f"sample_hz = {sample_hz!r}: must be > 0")
    return x


def weighted(x, sample_hz, weighting="Wk"):
    """The ISO 2631-1 weighted acceleration history [m/s^2]."""
    return iso_weighting(weighting).apply(_check(x, sample_hz), sample_hz)


def _rms(aw):
    return float(np.sqrt(np.mean(aw**2)))


def _vdv(aw, sample_hz):
    return float((np.sum(aw**4) / sample_hz) ** 0.25)


def _crest(aw):
    return float(np.max(np.abs(aw))) / _rms(aw)


def weighted_rms(x, sample_hz, weighting="Wk"):
    """a_w [m/s^2]: RMS of the weighted acceleration (ISO 2631-1 Eq. 1)."""
    return _rms(weighted(x, sample_hz, weighting))


def running_rms(aw, sample_hz, window_s=1.0):
    """Running RMS [m/s^2] of a weighted signal over ``window_s`` (linear integration, ISO 2631-1 Eq. 2)."""
    aw = np.asarray(aw, dtype=float)
    n = max(1, int(round(window_s * sample_hz)))
    c = np.concatenate([[0.0], np.cumsum(aw**2)])
    idx = np.arange(aw.size)
    lo = np.maximum(idx + 1 - n, 0)
    return np.sqrt((c[idx + 1] - c[lo]) / n)


def mtvv(x, sample_hz, weighting="Wk", window_s=1.0):
    """Maximum transient vibration value [m/s^2]: max of the 1 s running RMS (ISO 2631-1 Eq. 3)."""
    return float(np.max(running_rms(weighted(x, sample_hz, weighting), sample_hz, window_s)))


def vdv(x, sample_hz, weighting="Wk"):
    """Vibration dose value [m/s^1.75]: (int a_w^4 dt)^(1/4) (ISO 2631-1 Eq. 5)."""
    return _vdv(weighted(x, sample_hz, weighting), sample_hz)


def crest_factor(x, sample_hz, weighting="Wk"):
    """Crest factor [-]: peak |a_w| / a_w (ISO 2631-1 Sect. 6.2.1)."""
    return _crest(weighted(x, sample_hz, weighting))


def absorbed_power(x, sample_hz):
    """Absorbed power [W] of a vertical acceleration [m/s^2] (Pradko-Lee filter on ft/s^2)."""
    y = ABSORBED_POWER_FILTER.apply(_check(x, sample_hz) / FT, sample_hz)
    return float(np.mean(y**2))


def shock_peak_g(x, sample_hz, cutoff_hz=30.0, order=4):
    """Peak |acceleration| [g] after a causal ``order``-pole Butterworth low-pass at ``cutoff_hz``."""
    x = _check(x, sample_hz)
    if not cutoff_hz < sample_hz / 2:
        raise ValueError(f"cutoff_hz = {cutoff_hz!r}: must be below half the sample rate ({sample_hz / 2:g} Hz)")
    sos = signal.butter(order, cutoff_hz, fs=sample_hz, output="sos")
    return float(np.max(np.abs(signal.sosfilt(sos, x))) / G0)


def ride_metrics(x, sample_hz):
    """All ride metrics of one vertical acceleration signal, keys with their units (filtered once)."""
    x = _check(x, sample_hz)
    aw = weighted(x, sample_hz, "Wk")
    return {
        "peak_acceleration_mps2": float(np.max(np.abs(x))),
        "rms_acceleration_mps2": _rms(x),
        "weighted_rms_wk_mps2": _rms(aw),
        "mtvv_wk_mps2": float(np.max(running_rms(aw, sample_hz))),
        "vdv_wk_mps175": _vdv(aw, sample_hz),
        "crest_factor_wk": _crest(aw),
        "absorbed_power_w": absorbed_power(x, sample_hz),
        "shock_peak_g": shock_peak_g(x, sample_hz),
    }
