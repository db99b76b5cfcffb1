"""ISO 8608 road roughness classes: fitting, classification and synthesis.

ISO 8608 describes long-wave road unevenness by the one-sided displacement
PSD of a longitudinal profile, ``G_d(n) = G_d(n0) * (n / n0)^-w`` with
``n`` in cycles/m, reference frequency ``n0 = 0.1`` cycles/m and waviness
``w = 2`` for the class definition. Classes A..H are bands of ``G_d(n0)``
spaced by a factor of 4 (see :data:`CLASS_BOUNDS_M3`).

All PSDs here use the convention of :func:`roadtex.surface.psd.profile_psd`:
one-sided, m^3, ``variance = integral_0^inf G_d(n) dn``.
"""

from __future__ import annotations

import numpy as np
from scipy import special

__all__ = [
    "N0_CPM",
    "ISO_WAVINESS",
    "ISO_BAND_CPM",
    "CLASS_LETTERS",
    "CLASS_BOUNDS_M3",
    "CLASS_GEOMETRIC_MEAN_M3",
    "DEFAULT_SYNTH_BAND_CPM",
    "DEFAULT_BINS_PER_OCTAVE",
    "MIN_FIT_POINTS",
    "iso_psd",
    "class_from_gd0",
    "fit_gd0",
    "fit_waviness",
    "classify_profile_psd",
    "synthesize_profile",
    "synthesize_field_2d",
    "isotropic_psd_constant",
]

#: Reference spatial frequency of ISO 8608, cycles/m.
N0_CPM = 0.1

#: Waviness (PSD slope magnitude) used for the class definition.
ISO_WAVINESS = 2.0

#: Frequency band over which ISO 8608 evaluates road profiles, cycles/m
#: (wavelengths 90 m down to 0.35 m; eight octaves).
ISO_BAND_CPM = (0.011, 2.83)

#: Default band of :func:`synthesize_profile` / :func:`synthesize_field_2d`
#: in cycles/m; the upper limit is clipped to the Nyquist frequency.
DEFAULT_SYNTH_BAND_CPM = (0.011, 50.0)

CLASS_LETTERS = ("A", "B", "C", "D", "E", "F", "G", "H")

_UNIT = 1e-6  # ISO tabulates G_d(n0) in 1e-6 m^3
_A_UPPER = 32.0  # upper limit of class A in 1e-6 m^3
_CLASS_RATIO = 4.0  # each class spans a factor 4 in G_d(n0) (a factor 2 in rms)

#: Lower and upper bounds of ``G_d(n0)`` per class in m^3; the lower bound is
#: inclusive, the upper exclusive. A starts at 0 and H is open-ended.
CLASS_BOUNDS_M3 = {
    letter: (
        0.0 if i == 0 else _A_UPPER * _CLASS_RATIO ** (i - 1) * _UNIT,
        np.inf if i == len(CLASS_LETTERS) - 1 else _A_UPPER * _CLASS_RATIO**i * _UNIT,
    )
    for i, letter in enumerate(CLASS_LETTERS)
}

#: Nominal (geometric-mean) ``G_d(n0)`` per class in m^3, as tabulated in
#: ISO 8608. For A (lower bound 0) and H (open-ended) the values continue the
#: factor-4 pattern (16e-6 and 262144e-6 m^3).
CLASS_GEOMETRIC_MEAN_M3 = {
    letter: _A_UPPER / 2.0 * _CLASS_RATIO**i * _UNIT for i, letter in enumerate(CLASS_LETTERS)
}

#: Log-spaced bins per octave used when fitting. ISO 8608 smooths spectra in
#: octave or third-octave bands; whole octaves are the default because the
#: lowest octaves of a short profile hold only a few PSD ordinates, and the
#: log of a sparsely averaged periodogram is biased low (see
#: :func:`fit_gd0`), less so the more ordinates a bin holds.
DEFAULT_BINS_PER_OCTAVE = 1

#: Fewest PSD points in the band for a fit to be attempted.
MIN_FIT_POINTS = 3

_FIT_MAX_ITER = 20
_FIT_TOL = 1e-10


# ---------------------------------------------------------------------------
# model and classes
# ---------------------------------------------------------------------------


def iso_psd(n_cpm, gd0_m3: float, waviness: float = ISO_WAVINESS, n0_cpm: float = N0_CPM):
    """ISO 8608 displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-w`` in m^3.

    Parameters
    ----------
    n_cpm : array_like
        Spatial frequency in cycles/m (positive).
    gd0_m3 : float
        ``G_d(n0)`` in m^3.
    waviness : float, optional
        Slope magnitude ``w``. Default 2.
    n0_cpm : float, optional
        Reference frequency. Default :data:`N0_CPM`.
    """
    n = np.asarray(n_cpm, dtype=float)
    return gd0_m3 * (n / n0_cpm) ** (-waviness)


def class_from_gd0(gd0_m3: float) -> str:
    """ISO 8608 class letter for a given ``G_d(n0)`` in m^3.

    Lower bounds are inclusive: ``32e-6`` is class B, anything in
    ``[0, 32e-6)`` is A, anything ``>= 131072e-6`` is H.

    Raises
    ------
    ValueError
        If ``gd0_m3`` is negative or not finite.
    """
    g = float(gd0_m3)
    if not np.isfinite(g) or g < 0:
        raise ValueError(f"G_d(n0) must be a finite non-negative value in m^3, got {gd0_m3!r}")
    for letter in CLASS_LETTERS:
        lo, hi = CLASS_BOUNDS_M3[letter]
        if lo <= g < hi:
            return letter
    raise AssertionError("class table does not cover [0, inf)")  # pragma: no cover


# ---------------------------------------------------------------------------
# fitting
# ---------------------------------------------------------------------------


def _select_band(n_cpm, G_m3, band_cpm):
    n = np.asarray(n_cpm, dtype=float).ravel()
    G = np.asarray(G_m3, dtype=float).ravel()
    if n.shape != G.shape:
        raise ValueError(f"n_cpm and G_m3 must have the same length ({n.size} != {G.size})")
    lo, hi = float(band_cpm[0]), float(band_cpm[1])
    if not 0 < lo < hi:
        raise ValueError(f"band_cpm must satisfy 0 < low < high, got {band_cpm}")
    sel = (n >= lo) & (n <= hi) & np.isfinite(G) & (G > 0)
    if sel.sum() < MIN_FIT_POINTS:
        avail = (n.min(), n.max()) if n.size else (np.nan, np.nan)
        raise ValueError(
            f"only {int(sel.sum())} positive PSD points lie in the band {lo:g}-{hi:g} cycles/m "
            f"(need >= {MIN_FIT_POINTS}); the spectrum covers {avail[0]:g}-{avail[1]:g} cycles/m"
        )
    return n[sel], G[sel], (lo, hi)


def _log_bins(n, band, bins_per_octave):
    """Index of the log-spaced bin each frequency falls in (0-based)."""
    lo = band[0]
    return np.floor(np.log2(n / lo) * bins_per_octave).astype(int)


def _binned_flattened(n, G, band, w_flat, bins_per_octave, n0):
    """Bin means of the flattened spectrum ``G (n/n0)^w_flat``.

    Averaging the *linear* PSD within a bin (rather than its logarithm)
    avoids the downward bias of log-averaging chi-square distributed
    periodogram values (``E[ln X] = ln E[X] - 0.577`` for a raw periodogram
    ordinate); flattening first keeps the arithmetic mean of a steep
    spectrum from being dominated by the low-frequency edge of each bin.
    """
    flat = G * (n / n0) ** w_flat
    b = _log_bins(n, band, bins_per_octave)
    uniq, inv = np.unique(b, return_inverse=True)
    counts = np.bincount(inv)
    mean_flat = np.bincount(inv, weights=flat) / counts
    # geometric-mean frequency of the points actually in each bin
    n_bin = np.exp(np.bincount(inv, weights=np.log(n)) / counts)
    return n_bin, mean_flat, counts


def fit_gd0(
    n_cpm,
    G_m3,
    band_cpm=ISO_BAND_CPM,
    waviness: float = ISO_WAVINESS,
    bins_per_octave: int = DEFAULT_BINS_PER_OCTAVE,
    n0_cpm: float = N0_CPM,
) -> float:
    """Fit ``G_d(n0)`` with the waviness held fixed.

    Parameters
    ----------
    n_cpm, G_m3 : array_like
        PSD in cycles/m and m^3 (e.g. from :func:`~roadtex.surface.psd.profile_psd`).
    band_cpm : (float, float), optional
        Frequency band of the fit. Default :data:`ISO_BAND_CPM`.
    waviness : float, optional
        Fixed slope magnitude. Default 2.
    bins_per_octave : int, optional
        Log-spaced bins per octave. Default 1 (octave bands).
    n0_cpm : float, optional
        Reference frequency. Default 0.1.

    Returns
    -------
    float
        ``G_d(n0)`` in m^3.

    Notes
    -----
    The flattened spectrum ``G(n) (n/n0)^w`` is averaged within
    log-spaced bins (``bins_per_octave`` per octave, starting at the lower
    band edge); ``G_d(n0)`` is the geometric mean of the non-empty bin
    values, which is the least-squares fit of ``ln G = ln G_d(n0) - w
    ln(n/n0)`` with every bin weighted equally. Equal weight per bin makes
    each octave count equally, instead of letting the many high-frequency
    points of a linearly spaced FFT grid dominate.

    Accuracy: a periodogram ordinate with few degrees of freedom is
    roughly exponentially distributed, so the log of a bin mean is biased
    low when a bin holds few ordinates (``E[ln X] = ln E[X] - 0.577`` for a
    single raw ordinate). For one Hann-windowed 200 m profile at
    ``dx = 0.05`` m the fit is about 5 % low with about 13 % scatter;
    averaging four lanes (or segments) brings both to about 1 % and 7 %.

    Raises
    ------
    ValueError
        If fewer than :data:`MIN_FIT_POINTS` positive points lie in the band.
    """
    n, G, band = _select_band(n_cpm, G_m3, band_cpm)
    _, mean_flat, _ = _binned_flattened(n, G, band, waviness, bins_per_octave, n0_cpm)
    return float(np.exp(np.mean(np.log(mean_flat))))


def fit_waviness(
    n_cpm,
    G_m3,
    band_cpm=ISO_BAND_CPM,
    bins_per_octave: int = DEFAULT_BINS_PER_OCTAVE,
    n0_cpm: float = N0_CPM,
) -> tuple[float, float]:
    """Free-slope log-log least-squares fit ``G = G_d(n0) (n/n0)^-w``.

    Uses the same log-spaced binning as :func:`fit_gd0`. Since the bins are
    averaged after flattening with the current slope estimate, the fit is
    iterated (starting at ``w = 2``) until the slope stops changing; this
    converges in a few steps.

    Returns
    -------
    (gd0_m3, waviness) : tuple of float

    Raises
    ------
    ValueError
        If fewer than :data:`MIN_FIT_POINTS` positive points (or fewer than
        two non-empty bins) lie in the band.
    """
    n, G, band = _select_band(n_cpm, G_m3, band_cpm)
    w = ISO_WAVINESS
    gd0 = np.nan
    for _ in range(_FIT_MAX_ITER):
        n_bin, mean_flat, _ = _binned_flattened(n, G, band, w, bins_per_octave, n0_cpm)
        if n_bin.size < 2:
            raise ValueError(
                f"the band {band[0]:g}-{band[1]:g} cycles/m holds fewer than two frequency bins; "
                "cannot fit a slope"
            )
        # flattened ~ gd0 * (n/n0)^(w - w_true): the fitted slope corrects w
        slope, intercept = np.polyfit(np.log(n_bin / n0_cpm), np.log(mean_flat), 1)
        gd0 = float(np.exp(intercept))
        w_new = w - slope
        if abs(w_new - w) < _FIT_TOL:
            w = w_new
            break
        w = w_new
    return gd0, float(w)


def classify_profile_psd(n_cpm, G_m3, band_cpm=ISO_BAND_CPM, bins_per_octave: int = DEFAULT_BINS_PER_OCTAVE):
    """Classify a profile PSD according to ISO 8608.

    Parameters
    ----------
    n_cpm, G_m3 : array_like
        One-sided displacement PSD (cycles/m, m^3).
    band_cpm : (float, float), optional
        Requested band; clipped to the frequencies actually present.
    bins_per_octave : int, optional
        Binning of the fits (see :func:`fit_gd0`).

    Returns
    -------
    dict
        ``gd0_m3`` (fit with ``w = 2``), ``iso_class`` (letter from
        ``gd0_m3``), ``waviness`` and ``gd0_free_m3`` (free-slope fit),
        ``band_cpm`` (band actually used), ``n_points`` (PSD points in it).

    Raises
    ------
    ValueError
        If fewer than three frequency points fall in the band.
    """
    n = np.asarray(n_cpm, dtype=float).ravel()
    G = np.asarray(G_m3, dtype=float).ravel()
    ok = np.isfinite(n) & np.isfinite(G) & (G > 0) & (n > 0)
    if not ok.any():
        raise ValueError("classify_profile_psd: the PSD has no positive finite values")
    lo = max(float(band_cpm[0]), float(n[ok].min()))
    hi = min(float(band_cpm[1]), float(n[ok].max()))
    in_band = ok & (n >= lo) & (n <= hi)
    if lo >= hi or in_band.sum() < MIN_FIT_POINTS:
        raise ValueError(
            f"classify_profile_psd: only {int(in_band.sum())} PSD points fall in the band "
            f"{band_cpm[0]:g}-{band_cpm[1]:g} cycles/m (need >= {MIN_FIT_POINTS}); the spectrum covers "
            f"{n[ok].min():g}-{n[ok].max():g} cycles/m -- use a longer profile or a different band"
        )
    band = (lo, hi)
    gd0 = fit_gd0(n, G, band, ISO_WAVINESS, bins_per_octave)
    gd0_free, w = fit_waviness(n, G, band, bins_per_octave)
    return {
        "gd0_m3": gd0,
        "iso_class": class_from_gd0(gd0),
        "waviness": w,
        "gd0_free_m3": gd0_free,
        "band_cpm": band,
        "n_points": int(in_band.sum()),
    }


# ---------------------------------------------------------------------------
# synthesis
# ---------------------------------------------------------------------------


def _check_band(band_cpm, nyquist):
    lo, hi = float(band_cpm[0]), float(band_cpm[1])
    if not 0 < lo < hi:
        raise ValueError(f"band_cpm must satisfy 0 < low < high, got {band_cpm}")
    hi = min(hi, nyquist)
    if lo >= hi:
        raise ValueError(f"band lower limit {lo:g} cycles/m is not below the Nyquist frequency {nyquist:g}")
    return lo, hi


def synthesize_profile(
    gd0_m3: float,
    length_m: float,
    dx_m: float,
    rng: np.random.Generator,
    waviness: float = ISO_WAVINESS,
    band_cpm=DEFAULT_SYNTH_BAND_CPM,
    n0_cpm: float = N0_CPM,
) -> np.ndarray:
    """Random road profile with the one-sided PSD ``G_d(n0) (n/n0)^-w`` in a band.

    Parameters
    ----------
    gd0_m3 : float
        ``G_d(n0)`` in m^3 (e.g. ``CLASS_GEOMETRIC_MEAN_M3["C"]``).
    length_m : float
        Profile length in m; the profile has ``N = round(length_m / dx_m)``
        samples at ``x = k dx_m``, ``k = 0 .. N-1``.
    dx_m : float
        Sample spacing in m.
    rng : numpy.random.Generator
        Source of the random phases.
    waviness : float, optional
        Slope magnitude ``w``. Default 2.
    band_cpm : (float, float), optional
        Frequencies (cycles/m) that receive power; everything outside is
        zero. The upper limit is clipped to the Nyquist frequency
        ``1 / (2 dx_m)``. Default ``(0.011, 50.0)``.
    n0_cpm : float, optional
        Reference frequency. Default 0.1.

    Returns
    -------
    ndarray, shape (N,)
        Heights in m, zero mean.

    Notes
    -----
    The profile is a sum of cosines on the FFT grid ``n_k = k / (N dx)``::

        z(x) = sum_k  sqrt(2 G(n_k) dn) cos(2 pi n_k x + phi_k),   dn = 1/(N dx)

    with deterministic amplitudes and independent uniform phases ``phi_k``,
    evaluated by one inverse real FFT. Each cosine carries variance
    ``G(n_k) dn``, so the variance is exactly ``sum G dn`` and the
    (un-windowed) periodogram equals ``G(n_k)`` at every grid frequency for
    every realisation -- only the phases are random. The profile is
    periodic over its length, so it can be tiled without a seam. At the
    Nyquist bin (even ``N``) a cosine cannot take an arbitrary phase; that
    bin gets amplitude ``sqrt(G dn)`` with a random sign, which again
    carries variance ``G dn`` (the one-sided PSD is not doubled there).
    The lowest frequency present is ``max(band low, 1/length)``.
    """
    if not (length_m > 0 and dx_m > 0):
        raise ValueError(f"length_m and dx_m must be positive, got {length_m}, {dx_m}")
    if gd0_m3 < 0:
        raise ValueError(f"gd0_m3 must be non-negative, got {gd0_m3}")
    N = int(round(length_m / dx_m))
    if N < 2:
        raise ValueError(f"length_m / dx_m gives {N} samples; need at least 2")
    lo, hi = _check_band(band_cpm, 0.5 / dx_m)
    dn = 1.0 / (N * dx_m)
    n = np.fft.rfftfreq(N, dx_m)
    in_band = (n >= lo) & (n <= hi) & (n > 0)
    G = np.zeros_like(n)
    G[in_band] = iso_psd(n[in_band], gd0_m3, waviness, n0_cpm)

    amp = np.sqrt(2.0 * G * dn)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=n.size)
    if N % 2 == 0:
        amp[-1] = np.sqrt(G[-1] * dn)
        phase[-1] = np.pi * rng.integers(0, 2)
    # irfft of X_k = (N/2) a_k e^{i phi_k} yields sum_k a_k cos(2 pi n_k x + phi_k);
    # the Nyquist entry appears once in the inverse transform, hence N, not N/2.
    spec = 0.5 * N * amp * np.exp(1j * phase)
    if N % 2 == 0:
        spec[-1] = N * amp[-1] * np.exp(1j * phase[-1])
    spec[0] = 0.0
    return np.fft.irfft(spec, n=N)


def isotropic_psd_constant(gd0_m3: float, waviness: float = ISO_WAVINESS, n0_cpm: float = N0_CPM) -> float:
    """Prefactor ``K`` of the isotropic 2-D PSD ``C(q) = K q^-(1+w)`` matching ISO.

    ``C`` is in Persson's convention (m^4, ``q`` in rad/m, ``h_rms^2 =
    integral d^2q C``). A profile cut through an isotropic field with this
    ``C`` has the one-sided PSD ``G_d(n) = G_d(n0) (n/n0)^-w`` exactly when
    the power law extends over all ``q``.

    Notes
    -----
    The two-sided 1-D PSD (rad/m) of a straight cut along x is the
    projection ``C1D(qx) = integral C(sqrt(qx^2 + qy^2)) dqy``. For
    ``C = K q^-(1+w)`` substitute ``qy = qx t``::

        C1D(qx) = K |qx|^-w  integral_-inf^inf (1+t^2)^-(1+w)/2 dt
                = K |qx|^-w  B(1/2, w/2),     B(1/2, w/2) = sqrt(pi) Gamma(w/2) / Gamma((1+w)/2).

    The one-sided PSD in cycles/m is ``G_d(n) = 4 pi C1D(2 pi n)`` (a factor
    2 for folding, 2 pi for the change of variable ``dq = 2 pi dn``), so::

        K = G_d(n0) n0^w (2 pi)^w / (4 pi B(1/2, w/2)).

    For ``w = 2``, ``B = 2`` and ``K = (pi / 2) G_d(n0) n0^2``, i.e.
    ``C(q) = (pi/2) G_d(n0) n0^2 q^-3``.
    """
    if not waviness > 0:
        raise ValueError(f"an isotropic power law needs waviness > 0, got {waviness}")
    beta = special.beta(0.5, 0.5 * waviness)
    return gd0_m3 * n0_cpm**waviness * (2.0 * np.pi) ** waviness / (4.0 * np.pi * beta)


def _projected_fraction(qx, q_lo, q_hi, waviness):
    """``(1/B) * integral dt (1+t^2)^-(1+w)/2`` over the part of the cut ``|q| in [q_lo, q_hi]``.

    Uses ``integral_0^T (1+t^2)^-(1+w)/2 dt = B(1/2, w/2) I_u(1/2, w/2) / 2``
    with ``u = T^2 / (1 + T^2)`` (regularised incomplete beta ``I``).
    """
    qx = np.abs(qx)

    def half(T2):
        return 0.5 * special.betainc(0.5, 0.5 * waviness, T2 / (1.0 + T2))

    t2_hi = np.clip((q_hi / qx) ** 2 - 1.0, 0.0, None)
    t2_lo = np.clip((q_lo / qx) ** 2 - 1.0, 0.0, None)
    return 2.0 * (half(t2_hi) - half(t2_lo))


def synthesize_field_2d(
    gd0_m3: float,
    shape,
    dx: float,
    dy: float,
    rng: np.random.Generator,
    waviness: float = ISO_WAVINESS,
    band_cpm=DEFAULT_SYNTH_BAND_CPM,
    n0_cpm: float = N0_CPM,
    lateral_correction: bool = True,
) -> np.ndarray:
    """Isotropic 2-D random height field whose profiles follow ISO 8608.

    Parameters
    ----------
    gd0_m3 : float
        Target ``G_d(n0)`` of along-track profiles, m^3.
    shape : (int, int)
        Grid shape ``(nx, ny)``; axis 0 along track.
    dx, dy : float
        Pixel sizes in m.
    rng : numpy.random.Generator
        Source of the random phases.
    waviness : float, optional
        Slope magnitude ``w`` of the profile PSD (> 0). Default 2.
    band_cpm : (float, float), optional
        Band of ``|k| = |q| / (2 pi)`` (cycles/m) that receives power. The
        upper limit is clipped to ``min(1/(2 dx), 1/(2 dy))`` so that the
        band is a full disc on the FFT grid. Default ``(0.011, 50.0)``.
    n0_cpm : float, optional
        Reference frequency. Default 0.1.
    lateral_correction : bool, optional
        Rescale each along-track wavenumber column so that its discrete sum
        over ``qy`` equals the continuous projection integral (see Notes).
        Default True.

    Returns
    -------
    ndarray, shape (nx, ny)
        Heights in m, zero mean, periodic in both directions.

    Notes
    -----
    The 2-D spectrum is ``C(q) = K |q|^-(1+w)`` inside the band (Persson
    convention) with ``K`` from :func:`isotropic_psd_constant`; for ``w = 2``
    this is the ``|q|^-3`` law that projects onto a ``n^-2`` profile PSD.
    The field is ``IFFT2(a e^{i phi})`` with ``a = sqrt(C dqx dqy)`` and
    Hermitian uniform random phases (``phi(-q) = -phi(q)``), so every
    ``+-q`` pair is one cosine of fixed amplitude ``2 a``, the variance is
    exactly ``sum C dqx dqy`` and the expected one-sided PSD of every
    along-track profile at ``n = qx / (2 pi)`` is ``4 pi sum_qy C dqy``.

    That discrete lateral sum approximates the projection integral only if
    ``dqy = 2 pi / (ny dy)`` is small compared with ``qx``. On a narrow strip
    (a 4 m wide lane against 90 m wavelengths) it is not, and long waves
    would come out far too strong. With ``lateral_correction`` each column
    ``qx != 0`` is scaled by (continuous integral over the band) / (discrete
    sum), which makes the along-track PSD match
    ``G_d(n0) (n/n0)^-w`` times the band-truncation factor (close to 1
    except near the upper band edge) for any strip width; long waves then
    become nearly uniform across a narrow strip, as they are on a real
    road. The ``qx = 0`` column (purely lateral waves) is left as is. The
    correction is 1 for a wide field, where the field is isotropic.
    """
    nx, ny = (int(s) for s in shape)
    if nx < 2 or ny < 2:
        raise ValueError(f"shape must be at least (2, 2), got {shape}")
    if not (dx > 0 and dy > 0):
        raise ValueError(f"dx and dy must be positive, got {dx}, {dy}")
    lo, hi = _check_band(band_cpm, 0.5 * min(1.0 / dx, 1.0 / dy))
    q_lo, q_hi = 2.0 * np.pi * lo, 2.0 * np.pi * hi

    K = isotropic_psd_constant(gd0_m3, waviness, n0_cpm)
    qx = 2.0 * np.pi * np.fft.fftfreq(nx, dx)
    qy = 2.0 * np.pi * np.fft.fftfreq(ny, dy)
    dqx = 2.0 * np.pi / (nx * dx)
    dqy = 2.0 * np.pi / (ny * dy)
    qabs = np.hypot(qx[:, None], qy[None, :])
    in_band = (qabs >= q_lo) & (qabs <= q_hi)
    C = np.zeros((nx, ny))
    C[in_band] = K * qabs[in_band] ** (-(1.0 + waviness))

    if lateral_correction:
        discrete = C.sum(axis=1) * dqy
        nonzero_qx = qx != 0
        continuous = np.zeros(nx)
        beta = special.beta(0.5, 0.5 * waviness)
        continuous[nonzero_qx] = (
            K * np.abs(qx[nonzero_qx]) ** (-waviness) * beta
            * _projected_fraction(qx[nonzero_qx], q_lo, q_hi, waviness)
        )
        scale = np.ones(nx)
        fixable = nonzero_qx & (discrete > 0)
        scale[fixable] = continuous[fixable] / discrete[fixable]
        C *= scale[:, None]

    # Unit-modulus Hermitian phase factors: the FFT of real white noise has
    # uniformly distributed phases with X(-q) = conj(X(q)), so each +-q pair
    # becomes one cosine of deterministic amplitude (as in the 1-D
    # synthesis) and the few self-conjugate pixels get a random sign.
    noise_spec = np.fft.fft2(rng.standard_normal((nx, ny)))
    modulus = np.abs(noise_spec)
    phasor = np.divide(noise_spec, modulus, out=np.ones_like(noise_spec), where=modulus > 0)
    amp = np.sqrt(C * dqx * dqy)
    field = np.fft.ifft2(nx * ny * amp * phasor).real
    return field
