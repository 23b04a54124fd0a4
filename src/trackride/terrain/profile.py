"""Terrain profiles: loading, generators and the distance-to-time base input.

A profile is elevation z [m] (positive up) against distance s [m] along the path,
strictly increasing, any spacing, linearly interpolated. A vehicle at constant speed
v [m/s] starting at ``start_m`` sees the base input (Sect. 7.1)

    Y(t) = z(start + v t) - z(start),   t = distance / speed

so every run starts with the wheel at its static position on the local ground.

The measured ride courses shipped with trackride (``rms-course-1in``, ``-2in``,
``-4in``, ``halfround-2in``, ``-6in``, ``-8in``, ``-10in``, ``-14in``, ``-16in``) are Keweenaw Research Center profiles from Project Chrono
(BSD-3-Clause, Copyright (c) 2016, Project Chrono Development Team); see
``trackride/data/terrain/README.md``.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from importlib import resources
from os import PathLike
from pathlib import Path

import numpy as np

from .._checks import is_file
from ..errors import TerrainError

__all__ = [
    "Profile",
    "load_terrain",
    "shipped_terrains",
    "sinusoid",
    "half_sine_bump",
    "ramp",
    "step",
    "flat",
    "iso8608",
    "ISO8608_CLASSES",
]

#: ISO 8608 road classes: class-mean displacement PSD Gd(n0) [m^3] at n0 = 0.1 cycles/m.
#: (Tables that list 32, 128, ... x 1e-6 give the class upper limits, twice these.)
ISO8608_CLASSES = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1

_SHIPPED = {
    "rms-course-1in": "rms_course_1in.csv",
    "rms-course-2in": "rms_course_2in.csv",
    "rms-course-4in": "rms_course_4in.csv",
    "halfround-2in": "halfround_2in.csv",
    "halfround-6in": "halfround_6in.csv",
    "halfround-8in": "halfround_8in.csv",
    "halfround-10in": "halfround_10in.csv",
    "halfround-14in": "halfround_14in.csv",
    "halfround-16in": "halfround_16in.csv",
}


@dataclass(frozen=True)
class Profile:
    """A terrain profile: ``distance_m`` (strictly increasing) and ``elevation_m`` [m], positive up."""

    distance_m: np.ndarray
    elevation_m: np.ndarray
    name: str = "profile"
    source: str = ""
    _origin: str = field(default="", repr=False, compare=False)
    #: (start, end) [m] of the rough section the course's roughness refers to, where known.
    rough_section_m: tuple | None = field(default=None, compare=False)

    def __post_init__(self):
        where = self._origin or self.name
        d = np.asarray(self.distance_m, dtype=float)
        z = np.asarray(self.elevation_m, dtype=float)
        if d.ndim != 1 or z.ndim != 1 or d.shape != z.shape:
            raise TerrainError(f"{where}: distance_m and elevation_m must be 1-D arrays of one length, got {d.shape} and {z.shape}")
        if d.size < 2:
            raise TerrainError(f"{where}: {d.size} point(s); a profile needs at least 2")
        bad = np.nonzero(~np.isfinite(d) | ~np.isfinite(z))[0]
        if bad.size:
            i = int(bad[0])
            raise TerrainError(f"{where}: point {i} (distance {d[i]!r}, elevation {z[i]!r}) is not finite; NaN and inf are not allowed")
        steps = np.diff(d)
        if np.any(steps == 0.0):
            i = int(np.nonzero(steps == 0.0)[0][0]) + 1
            raise TerrainError(f"{where}: distance {d[i]:g} m is duplicated at point {i}; distances must be strictly increasing")
        if np.any(steps < 0.0):
            i = int(np.nonzero(steps < 0.0)[0][0]) + 1
            raise TerrainError(f"{where}: distance {d[i]:g} m at point {i} is below the one before ({d[i-1]:g} m); distances must be sorted")
        d, z = d.copy(), z.copy()
        d.flags.writeable = False  # profiles are immutable: they are shared (cached) between runs
        z.flags.writeable = False
        object.__setattr__(self, "distance_m", d)
        object.__setattr__(self, "elevation_m", z)

    @cached_property
    def sha256(self) -> str:
        """Content hash of the profile's points (a changed file changes it); computed once."""
        import hashlib

        h = hashlib.sha256(np.ascontiguousarray(self.distance_m).tobytes())
        h.update(np.ascontiguousarray(self.elevation_m).tobytes())
        return h.hexdigest()

    @property
    def length_m(self) -> float:
        """Covered distance [m]."""
        return float(self.distance_m[-1] - self.distance_m[0])

    def detrended_rms(self, start_m=None, end_m=None) -> float:
        """RMS elevation [m] after removing the least-squares line (the ride-course roughness).

        Over ``[start_m, end_m]``, by default the rough section where known, else the whole
        profile; on a uniform grid of the profile's median spacing.
        """
        lo, hi = self.rough_section_m or (self.distance_m[0], self.distance_m[-1])
        lo = lo if start_m is None else start_m
        hi = hi if end_m is None else end_m
        if not hi > lo:
            raise TerrainError(f"{self._origin or self.name}: detrended_rms window {lo:g} m to {hi:g} m is empty")
        step = float(np.median(np.diff(self.distance_m)))
        s = np.arange(lo, hi + 0.5 * step, step)
        z = self.elevation(s)
        coef = np.polyfit(s - s.mean(), z, 1)
        return float(np.sqrt(np.mean((z - np.polyval(coef, s - s.mean())) ** 2)))

    def elevation(self, s):
        """Elevation [m] at distance(s) ``s`` [m], linear interpolation."""
        return np.interp(s, self.distance_m, self.elevation_m)

    def check_run(self, speed_mps: float, duration_s: float, start_m: float = 0.0) -> None:
        """Raise :class:`TerrainError` unless the run stays on the profile."""
        where = self._origin or self.name
        end = start_m + speed_mps * duration_s
        if start_m < self.distance_m[0] or end > self.distance_m[-1] * (1 + 1e-12):
            raise TerrainError(
                f"{where}: the run covers {start_m:g} m to {end:g} m ({speed_mps * 3.6:g} km/h for "
                f"{duration_s:g} s) but the profile spans {self.distance_m[0]:g} m to {self.distance_m[-1]:g} m; "
                "allowed: a start and duration that stay on the profile"
            )

    def base_input(self, speed_mps: float, duration_s: float, start_m: float = 0.0):
        """Knots (t [s], Y [m]) of the base input Y(t) = z(start + v t) - z(start) over the run.

        Linear between knots, exactly as the profile is between its points.
        """
        self.check_run(speed_mps, duration_s, start_m)
        end = start_m + speed_mps * duration_s
        z0 = float(self.elevation(start_m))
        inside = (self.distance_m > start_m) & (self.distance_m < end)
        s = np.concatenate([[start_m], self.distance_m[inside], [end]])
        return (s - start_m) / speed_mps, self.elevation(s) - z0

    def envelope(self, wheel_radius_m: float) -> "Profile":
        """The effective input of a rigid wheel of radius ``wheel_radius_m`` [m] rolling on this profile.

        Wheel-centre path minus the radius (level ground unchanged), exact to 0.1 mm; see
        :func:`trackride.envelope.wheel_envelope`.
        """
        from .envelope import wheel_envelope

        return wheel_envelope(self, wheel_radius_m)

    def window(self, start_m: float, end_m: float) -> "Profile":
        """The part of the profile between two distances [m] (for plots)."""
        inside = (self.distance_m > start_m) & (self.distance_m < end_m)
        s = np.concatenate([[start_m], self.distance_m[inside], [end_m]])
        return Profile(s, self.elevation(s), name=self.name, source=self.source)


def shipped_terrains() -> list[str]:
    """Names of the terrain profiles shipped with trackride."""
    return list(_SHIPPED)


def _read_csv(text: str, origin: str) -> tuple[np.ndarray, np.ndarray]:
    """(distance [m], elevation [m]) of a ``distance_m,elevation_m`` CSV text; errors name the line and carry
    ``key`` (the column or ``"header"``) and ``value`` (the text found).

    A well-formed file is parsed by NumPy's C reader (a 10 000-line course in milliseconds, where the line-by-line
    reader took tens: a run given a file path reads it every call); anything it refuses is read line by line
    (:func:`_read_csv_rows`), which judges it and names the line. Both give the numbers float() reads."""
    fast = _read_csv_fast(text)
    return fast if fast is not None else _read_csv_rows(text, origin)


def _read_csv_fast(text: str):
    """(distance, elevation) of a CSV text whose header is ``distance_m,elevation_m`` and whose every other line is
    two or more numeric cells (or empty), by ``numpy.loadtxt``; None for anything else (its judge is
    :func:`_read_csv_rows`)."""
    head, _, body = text.partition("\n")
    if [c.strip() for c in head.split(",")][:2] != ["distance_m", "elevation_m"] or not body.strip():
        return None
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", usecols=(0, 1), ndmin=2, comments=None, quotechar='"',
                          dtype=np.float64)
    except ValueError:
        return None
    return np.ascontiguousarray(data[:, 0]), np.ascontiguousarray(data[:, 1])


def _read_csv_rows(text: str, origin: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_read_csv` line by line (Python's csv reader): every error names its line."""
    rows = list(csv.reader(text.splitlines()))
    if not rows:
        raise TerrainError(f"{origin}: empty file; expected a header 'distance_m,elevation_m' and data rows",
                           key="header", value="")
    header = [c.strip() for c in rows[0]]
    if header[:2] != ["distance_m", "elevation_m"]:
        raise TerrainError(f"{origin}: header {','.join(header)[:80]!r}; expected 'distance_m,elevation_m'",
                           key="header", value=",".join(header))
    d, z = [], []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) < 2:
            raise TerrainError(f"{origin}, line {lineno}: {','.join(row)[:80]!r} has {len(row)} column(s); "
                               "expected distance_m,elevation_m", key=f"line {lineno}", value=",".join(row))
        for column, cell, out in (("distance_m", row[0], d), ("elevation_m", row[1], z)):
            try:
                out.append(float(cell))
            except ValueError:
                raise TerrainError(f"{origin}, line {lineno}: {','.join(row[:2])[:80]!r} is not numeric "
                                   f"({column} = {cell[:40]!r})", key=column, value=cell) from None
    return np.array(d), np.array(z)


@lru_cache(maxsize=None)
def _shipped(name: str) -> Profile:
    """A shipped profile, read once per process (profiles are immutable)."""
    res = resources.files("trackride") / "data" / "terrain" / _SHIPPED[name]
    d, z = _read_csv(res.read_text(encoding="utf-8"), f"terrain {name!r}")
    rough = (100.0, 404.8) if name.startswith("rms-course") else None
    return Profile(d, z, name=name, source="Keweenaw Research Center ride course via Project Chrono (BSD-3-Clause)",
                   rough_section_m=rough)


def _read_text(path: Path) -> str:
    """A terrain file's text (UTF-8); a TerrainError naming the file otherwise."""
    try:
        return path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TerrainError(f"{path}: not UTF-8 text (byte {exc.start}); a terrain file is a UTF-8 CSV",
                           key="terrain", value=str(path)) from None
    except OSError as exc:
        raise TerrainError(f"{path}: cannot be read ({exc.strerror})", key="terrain", value=str(path)) from None


def load_terrain(path_or_name) -> Profile:
    """A profile from a CSV file (``distance_m,elevation_m``) or a shipped name (e.g. ``rms-course-2in``)."""
    if isinstance(path_or_name, Profile):
        return path_or_name
    if not isinstance(path_or_name, (str, PathLike)):
        raise TerrainError(f"terrain = {path_or_name!r}: must be a Profile, a CSV file path or a shipped name "
                           f"({', '.join(_SHIPPED)})", key="terrain", value=path_or_name)
    text = str(path_or_name)
    if text in _SHIPPED:
        return _shipped(text)
    path = Path(text)
    if not is_file(path):
        raise TerrainError(f"terrain = {text[:200]!r}: no such file, and not a shipped profile ({', '.join(_SHIPPED)})",
                           key="terrain", value=path_or_name)
    d, z = _read_csv(_read_text(path), str(path))
    return Profile(d, z, name=path.stem, source=str(path), _origin=str(path))


def _grid(length_m: float, spacing_m: float, what: str) -> np.ndarray:
    if not (length_m > 0 and math.isfinite(length_m)):
        raise TerrainError(f"{what}: length_m = {length_m!r}; allowed > 0")
    if not (spacing_m > 0 and spacing_m < length_m):
        raise TerrainError(f"{what}: spacing_m = {spacing_m!r}; allowed 0 < spacing_m < length_m")
    n = int(math.ceil(length_m / spacing_m))
    return np.linspace(0.0, n * spacing_m, n + 1)


def flat(length_m: float = 1000.0, spacing_m: float = 1.0) -> Profile:
    """Level ground [m]."""
    s = _grid(length_m, spacing_m, "flat")
    return Profile(s, np.zeros_like(s), name="flat", source="generated")


def sinusoid(amplitude_m: float, wavelength_m: float, length_m: float, spacing_m: float = 0.01, lead_in_m: float = 0.0) -> Profile:
    """z = amplitude sin(2 pi (s - lead_in) / wavelength) after ``lead_in_m`` of level ground [m]."""
    if not wavelength_m > 0:
        raise TerrainError(f"sinusoid: wavelength_m = {wavelength_m!r}; allowed > 0")
    s = _grid(length_m, spacing_m, "sinusoid")
    z = np.where(s >= lead_in_m, amplitude_m * np.sin(2 * np.pi * (s - lead_in_m) / wavelength_m), 0.0)
    return Profile(s, z, name=f"sinusoid-{amplitude_m:g}m-{wavelength_m:g}m", source="generated")


def half_sine_bump(height_m: float, bump_length_m: float, at_m: float, length_m: float, spacing_m: float = 0.01) -> Profile:
    """One half-sine bump of ``height_m`` and base ``bump_length_m`` starting at ``at_m`` [m]."""
    if not bump_length_m > 0:
        raise TerrainError(f"half_sine_bump: bump_length_m = {bump_length_m!r}; allowed > 0")
    s = _grid(length_m, spacing_m, "half_sine_bump")
    u = (s - at_m) / bump_length_m
    z = np.where((u > 0) & (u < 1), height_m * np.sin(np.pi * np.clip(u, 0, 1)), 0.0)
    return Profile(s, z, name=f"bump-{height_m:g}m-{bump_length_m:g}m", source="generated")


def ramp(height_m: float, ramp_length_m: float, at_m: float, length_m: float, spacing_m: float = 0.01) -> Profile:
    """Level ground rising linearly by ``height_m`` over ``ramp_length_m`` from ``at_m`` [m]."""
    if not ramp_length_m > 0:
        raise TerrainError(f"ramp: ramp_length_m = {ramp_length_m!r}; allowed > 0")
    s = _grid(length_m, spacing_m, "ramp")
    z = height_m * np.clip((s - at_m) / ramp_length_m, 0.0, 1.0)
    return Profile(s, z, name=f"ramp-{height_m:g}m-{ramp_length_m:g}m", source="generated")


def step(height_m: float, at_m: float, length_m: float, spacing_m: float = 0.01) -> Profile:
    """A step of ``height_m`` at ``at_m`` [m], as a ramp over one grid spacing."""
    p = ramp(height_m, spacing_m, at_m, length_m, spacing_m)
    return Profile(p.distance_m, p.elevation_m, name=f"step-{height_m:g}m", source="generated")


def lead_in(distance_m, elevation_m, lead_in_m, spacing_m):
    """(distance [m], elevation [m]) of a generated profile starting at 0 with ``lead_in_m`` [m] of level ground
    before it, the profile blending in over its first metre (z times s / 1 m); unchanged if ``lead_in_m`` is 0."""
    s, z = np.asarray(distance_m, float), np.asarray(elevation_m, float)
    if not lead_in_m > 0:
        return s, z
    z = z * np.clip(s / 1.0, 0.0, 1.0)
    s = np.concatenate([np.arange(0.0, lead_in_m, spacing_m), s + lead_in_m])
    return s, np.concatenate([np.zeros(s.size - z.size), z])


def iso8608(road_class, length_m, *, spacing_m=0.05, seed=0, waviness=2.0, band_cycles_per_m=(0.011, 2.83),
            gd_n0_m3=None, lead_in_m=0.0) -> Profile:
    """An ISO 8608 random road profile of class ``road_class`` ("A".."H") [m].

    Displacement PSD (one-sided) Gd(n) = Gd(n0) (n / n0)^-w, n0 = 0.1 cycles/m, w =
    ``waviness`` (2), with the class-mean Gd(n0) of :data:`ISO8608_CLASSES` (or
    ``gd_n0_m3``). Built as a sum of cosines on the frequency grid k / L of the profile
    length, amplitude sqrt(2 Gd(n_k) dn), uniform random phase (``seed``), over the
    spatial band ``band_cycles_per_m`` (default the standard's 0.011 to 2.83 cycles/m);
    evaluated by an inverse FFT on a grid of ``spacing_m``. ``lead_in_m`` of level
    ground is prepended, blending into the profile over one metre.
    """
    if gd_n0_m3 is None:
        if road_class not in ISO8608_CLASSES:
            raise TerrainError(f"iso8608: road_class = {road_class!r}; allowed {', '.join(ISO8608_CLASSES)}")
        gd_n0_m3 = ISO8608_CLASSES[road_class]
    n_lo, n_hi = band_cycles_per_m
    if not (0 < n_lo < n_hi):
        raise TerrainError(f"iso8608: band_cycles_per_m = {band_cycles_per_m!r}; allowed 0 < low < high")
    if not n_hi <= 0.5 / spacing_m:
        raise TerrainError(f"iso8608: band upper edge {n_hi:g} cycles/m is above the grid's Nyquist {0.5 / spacing_m:g}; reduce spacing_m")
    s = _grid(length_m, spacing_m, "iso8608")
    n_pts = s.size
    dn = 1.0 / (n_pts * spacing_m)
    n = np.arange(n_pts // 2 + 1) * dn
    in_band = (n >= n_lo) & (n <= n_hi)
    gd = np.zeros_like(n)
    gd[in_band] = gd_n0_m3 * (n[in_band] / ISO8608_N0) ** (-waviness)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2 * np.pi, n.size)
    amp = np.sqrt(2.0 * gd * dn)
    # irfft: x_j = (1/N) sum_k X_k e^{2 pi i k j / N}; a cosine of amplitude a needs |X_k| = a N / 2
    spectrum = amp * n_pts / 2.0 * np.exp(1j * phase)
    z = np.fft.irfft(spectrum, n=n_pts)
    s, z = lead_in(s, z, lead_in_m, spacing_m)
    label = road_class if road_class else f"Gd={gd_n0_m3:g}"
    return Profile(s, z, name=f"iso8608-{label}-seed{seed}", source=f"ISO 8608 class {label}, w = {waviness:g}, seed {seed}",
                   rough_section_m=(float(lead_in_m), float(s[-1])))
