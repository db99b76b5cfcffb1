"""Power spectral densities of road height profiles and height maps.

Two estimators live here:

* :func:`profile_psd` -- the one-sided along-track *displacement* PSD
  ``G_d(n)`` used by ISO 8608 (units m^3 = m^2 per cycle/m, spatial frequency
  ``n`` in cycles/m), Welch-averaged over segments and over the lanes
  (columns) of a height grid.
* :func:`area_psd_radial` -- the isotropic (radially averaged) 2-D PSD
  ``C(q)`` in Persson's convention (units m^4, wavevector ``q`` in rad/m), as
  used in rubber-friction and contact-mechanics theory.

Grid convention: ``z[ix, iy]`` with shape ``(nx, ny)``; axis 0 runs along the
track with step ``dx`` (m), axis 1 is lateral with step ``dy`` (m). NaN marks
missing samples.

Relation to SurfaceTopography 1.25 (verified in ``tests/test_psd.py``)
--------------------------------------------------------------------
* 1-D: ``UniformLineScan.power_spectrum_from_profile`` returns ``C1D(q)``
  (m^3, rad/m) with ``h_rms^2 = (1/pi) * integral_0^{pi/dx} C1D dq``. For the
  same (detrended) profile and the same window,
  ``G_d(n) = 2 * C1D(q = 2 pi n)`` bin by bin. SurfaceTopography does not
  detrend, applies a Hann window by default to non-periodic line scans and
  drops the Nyquist bin.
* 2-D: ``Topography.power_spectrum_from_area`` returns ``(2 pi)^2 * C(q)``
  with ``C`` as defined here, i.e. its ``h_rms^2 = (1/(2 pi)) * integral
  q C_ST dq``. Bin-by-bin agreement (to 1e-9) needs the same bins and no
  window on either side.

Quirks of SurfaceTopography 1.25 met while verifying this:

* ``window=None`` does not mean "no window" for a non-periodic container:
  both spectra then apply a Hann window (radial in 2-D, unlike the
  separable one used here). Use ``periodic=True`` or ``window="None"``
  (the string) to switch it off.
* Windows are power-normalised (``w * sqrt(N / sum w^2)``), like ours.
* Explicit bin edges through ``collocation`` fail: an ndarray raises
  numpy's ambiguous-array error, a list a ``TypeError``.
  ``collocation="linear"`` uses edges ``linspace(min(dqx, dqy), q_max,
  nb_points + 1)`` with right-closed bins, so the ring at exactly the
  fundamental is discarded.
* The default log-binned 1-D result is a masked array with masked (empty)
  bins at low ``q``.
"""

from __future__ import annotations

import numpy as np

from roadtex.surface import chunks


def _signal():
    # Imported on first use: scipy.signal takes about a second to import, which every
    # friction-estimate job (360 in the study) would pay without computing a spectrum.
    from scipy import signal

    return signal

__all__ = ["profile_psd", "area_psd_radial", "DEFAULT_MAX_GAP_SAMPLES"]

#: Longest run of NaN (in samples) that :func:`profile_psd` bridges by linear
#: interpolation. A few samples of a texture/unevenness profile are well
#: below the shortest wavelength of interest, so interpolating them barely
#: touches the spectrum; longer gaps would remove real short-wave power.
DEFAULT_MAX_GAP_SAMPLES = 5

#: Fraction of the segment length by which consecutive Welch segments overlap.
#: 50 % is the customary choice for a Hann window (near-optimal variance
#: reduction per unit of data).
DEFAULT_OVERLAP = 0.5

#: Shortest segment (in samples) for which a spectrum is worth computing.
MIN_SEGMENT_SAMPLES = 8

#: Default largest fraction of missing pixels tolerated by
#: :func:`area_psd_radial` before it refuses to fill holes with the plane.
DEFAULT_MAX_MISSING_FRACTION = 0.1

#: Log-spaced radial bins per decade when ``spacing="log"``.
DEFAULT_LOG_BINS_PER_DECADE = 10

_TWO_PI = 2.0 * np.pi


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def _nan_runs(bad: np.ndarray) -> list[tuple[int, int]]:
    """Return ``(start, stop)`` index pairs of consecutive ``True`` runs."""
    if not bad.any():
        return []
    padded = np.concatenate(([False], bad, [False])).astype(np.int8)
    edges = np.diff(padded)
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return list(zip(starts.tolist(), stops.tolist()))


def _fill_short_gaps(lane: np.ndarray, max_gap: int) -> tuple[np.ndarray, int]:
    """Bridge NaN runs of at most ``max_gap`` samples; return filled lane and count.

    Interior runs are linearly interpolated. Runs touching an end of the lane
    cannot be interpolated, so short ones take the nearest valid value;
    long runs stay NaN and are dealt with by segment rejection.
    """
    out = lane.copy()
    bad = ~np.isfinite(out)
    n = out.size
    filled = 0
    for start, stop in _nan_runs(bad):
        length = stop - start
        if length > max_gap:
            continue
        if start == 0 and stop == n:
            continue
        if start == 0:
            out[start:stop] = out[stop]
        elif stop == n:
            out[start:stop] = out[start - 1]
        else:
            left, right = out[start - 1], out[stop]
            frac = np.arange(1, length + 1) / (length + 1)
            out[start:stop] = left + (right - left) * frac
        filled += length
    return out, filled


def _as_lanes(z: np.ndarray) -> np.ndarray:
    arr = np.asarray(z, dtype=float)
    if arr.ndim == 1:
        return arr[:, np.newaxis]
    if arr.ndim != 2:
        raise ValueError(f"z must be a 1-D profile or a 2-D grid z[ix, iy]; got shape {arr.shape}")
    return arr


def _window_name(window):
    # ``None`` reads naturally as "no window"; scipy spells that "boxcar".
    return "boxcar" if window is None else window


# ---------------------------------------------------------------------------
# 1-D along-track PSD
# ---------------------------------------------------------------------------


def profile_psd(
    z,
    dx: float,
    segment_length: float | None = None,
    window="hann",
    detrend="linear",
    min_valid_fraction: float = 0.9,
    overlap: float = DEFAULT_OVERLAP,
    max_gap_samples: int = DEFAULT_MAX_GAP_SAMPLES,
):
    """One-sided along-track displacement PSD ``G_d(n)`` (Welch estimate).

    Parameters
    ----------
    z : array_like
        Heights in m, either a 1-D profile of length ``nx`` or a grid
        ``z[ix, iy]`` of shape ``(nx, ny)`` whose columns are lanes. NaN marks
        missing samples.
    dx : float
        Along-track sample spacing in m.
    segment_length : float, optional
        Welch segment length in m. ``None`` (default) uses the whole profile
        as a single segment per lane, which gives the finest frequency
        resolution ``dn = 1 / (nx dx)``. The segment is rounded to a whole
        number of samples.
    window : str or tuple or None, optional
        Any window understood by :func:`scipy.signal.get_window`; ``None`` or
        ``"boxcar"`` means no taper. Default ``"hann"``.
    detrend : {"linear", "constant", False, None}, optional
        Trend removed from each segment before windowing (passed to
        :func:`scipy.signal.welch`). Default ``"linear"``.
    min_valid_fraction : float, optional
        Lanes whose fraction of finite samples is below this are dropped
        entirely. Default 0.9.
    overlap : float, optional
        Fractional overlap of consecutive segments, in ``[0, 1)``. Default 0.5.
    max_gap_samples : int, optional
        NaN runs of at most this many samples are bridged by linear
        interpolation (short runs at the lane ends take the nearest valid
        value). Default :data:`DEFAULT_MAX_GAP_SAMPLES`.

    Returns
    -------
    n_cpm : ndarray
        Spatial frequencies in cycles/m, ``k / (nseg dx)`` for
        ``k = 1 .. nseg // 2`` (``n = 0`` is excluded).
    G_m3 : ndarray
        One-sided displacement PSD in m^3 (m^2 per cycle/m).
    info : dict
        ``lanes_total``, ``lanes_used``, ``segments_used``,
        ``segments_rejected`` (segments still containing NaN after gap
        filling), ``samples_filled``, ``nperseg``, ``dn_cpm``,
        ``segment_variance_m2`` (mean variance of the detrended,
        un-windowed segments) and ``windowed_variance_m2`` (mean of
        ``sum((w x)^2) / sum(w^2)`` over the detrended segments).

    Notes
    -----
    **Normalisation.** Each detrended segment ``x`` is multiplied by the
    window ``w`` and its periodogram is divided by ``fs * sum(w**2)``
    (``fs = 1/dx``) -- the window *power* correction, not the amplitude
    (coherent gain) correction -- and folded to one side (doubled except at
    ``n = 0`` and the Nyquist bin). Parseval then holds in the form::

        sum(G) * dn  ==  sum((w x)**2) / sum(w**2)      (incl. the n = 0 bin)

    which, for a stationary profile, is an unbiased estimate of its variance
    regardless of the window; for ``window=None`` it is exactly the mean
    square of the detrended segment. Because ``n = 0`` is dropped from the
    output, ``sum(G) * dn`` falls short of this by the (small) residual mean
    of the windowed segment.

    **Averaging.** Segment spectra are averaged with equal weight over all
    accepted segments of all accepted lanes. Segments that still contain
    NaN after gap filling (long gaps, long runs at the ends) are skipped, so
    with ``segment_length=None`` a lane with a long gap is not used.

    Raises
    ------
    ValueError
        If the input is all NaN, if no lane reaches ``min_valid_fraction``,
        if no NaN-free segment remains, or on inconsistent parameters.
    """
    lanes = _as_lanes(z)
    nx, n_lanes = lanes.shape
    if not dx > 0:
        raise ValueError(f"dx must be positive, got {dx}")
    if not 0.0 <= overlap < 1.0:
        raise ValueError(f"overlap must be in [0, 1), got {overlap}")
    if not np.isfinite(lanes).any():
        raise ValueError("profile_psd: input is entirely NaN (no valid height samples)")

    if segment_length is None:
        nperseg = nx
    else:
        nperseg = int(round(segment_length / dx))
        if nperseg > nx:
            raise ValueError(
                f"segment_length {segment_length} m ({nperseg} samples) exceeds the profile length "
                f"({nx} samples = {nx * dx} m)"
            )
    if nperseg < MIN_SEGMENT_SAMPLES:
        raise ValueError(f"segments of {nperseg} samples are too short (need >= {MIN_SEGMENT_SAMPLES})")
    step = max(1, int(round(nperseg * (1.0 - overlap))))
    starts = np.arange(0, nx - nperseg + 1, step)

    valid_fraction = np.isfinite(lanes).mean(axis=0)
    keep = valid_fraction >= min_valid_fraction
    if not keep.any():
        raise ValueError(
            f"profile_psd: no lane has at least {min_valid_fraction:.0%} valid samples "
            f"(best lane: {valid_fraction.max():.1%})"
        )

    win = _window_name(window)
    if detrend is None:
        detrend = False
    w = _signal().get_window(win, nperseg)
    w_power = np.sum(w**2)
    # Segment spectra are summed block by block of lanes (chunks.CHUNK_CELLS cells of
    # segments at a time), so a long road never holds all its segments at once.
    kept = np.flatnonzero(keep)
    pxx_sum = None
    n_cpm = None
    var_sum = 0.0
    windowed_sum = 0.0
    n_segments = 0
    samples_filled = 0
    rejected = 0
    lanes_used = 0
    for block in chunks.column_blocks(nperseg * starts.size, kept.size):
        segments = []
        for j in kept[block]:
            lane, filled = _fill_short_gaps(lanes[:, j], max_gap_samples)
            samples_filled += filled
            lane_segments = [lane[s : s + nperseg] for s in starts]
            good = [seg for seg in lane_segments if np.isfinite(seg).all()]
            rejected += len(lane_segments) - len(good)
            if good:
                lanes_used += 1
                segments.extend(good)
        if not segments:
            continue
        seg = np.vstack(segments)
        # One welch call per segment row (noverlap=0, nperseg = row length) gives
        # the properly scaled one-sided density of each segment; averaging rows
        # ourselves lets us skip NaN segments, which welch cannot do.
        n_cpm, pxx = _signal().welch(
            seg,
            fs=1.0 / dx,
            window=win,
            nperseg=nperseg,
            noverlap=0,
            detrend=detrend,
            scaling="density",
            return_onesided=True,
            axis=-1,
        )
        pxx_sum = pxx.sum(axis=0) if pxx_sum is None else pxx_sum + pxx.sum(axis=0)
        seg_d = seg if detrend is False else _signal().detrend(seg, axis=-1, type=detrend)
        windowed_sum += float(np.sum(np.sum((seg_d * w) ** 2, axis=-1) / w_power))
        var_sum += float(np.sum(np.var(seg_d, axis=-1)))
        n_segments += seg.shape[0]
    if not n_segments:
        raise ValueError(
            "profile_psd: every segment still contains NaN after bridging gaps of "
            f"<= {max_gap_samples} samples; use shorter segments or fill the data"
        )
    G = pxx_sum / n_segments

    info = {
        "lanes_total": int(n_lanes),
        "lanes_used": int(lanes_used),
        "segments_used": int(n_segments),
        "segments_rejected": int(rejected),
        "samples_filled": int(samples_filled),
        "nperseg": int(nperseg),
        "dn_cpm": 1.0 / (nperseg * dx),
        "segment_variance_m2": var_sum / n_segments,
        "windowed_variance_m2": windowed_sum / n_segments,
    }
    return n_cpm[1:], G[1:], info


# ---------------------------------------------------------------------------
# 2-D radially averaged PSD
# ---------------------------------------------------------------------------


def _remove_plane(z: np.ndarray, valid: np.ndarray, dx: float, dy: float, detrend) -> np.ndarray:
    """Subtract a least-squares plane (or the mean) fitted to the valid pixels."""
    nx, ny = z.shape
    if detrend is None or detrend is False:
        return z.copy()
    if detrend == "mean":
        return z - z[valid].mean()
    if detrend != "plane":
        raise ValueError(f"detrend must be 'plane', 'mean' or None, got {detrend!r}")
    # Centred coordinates keep the normal equations well conditioned.
    x = (np.arange(nx) - (nx - 1) / 2.0) * dx
    y = (np.arange(ny) - (ny - 1) / 2.0) * dy
    # Broadcast views, not meshgrids: the same values without two full-size arrays per tile.
    X, Y = np.broadcast_to(x[:, None], z.shape), np.broadcast_to(y[None, :], z.shape)
    A = np.column_stack([np.ones(valid.sum()), X[valid], Y[valid]])
    coef, *_ = np.linalg.lstsq(A, z[valid], rcond=None)
    return z - (coef[0] + coef[1] * x[:, None] + coef[2] * y[None, :])


def _radial_edges(dqx: float, dqy: float, q_max: float, nbins, spacing: str, q_edges) -> np.ndarray:
    """Radial bin edges in rad/m: explicit ``q_edges``, or ``nbins`` rings of the given spacing."""
    if q_edges is None:
        dq = min(dqx, dqy)
        if spacing == "linear":
            # Rings centred on multiples of dq; edges at half-integers never
            # coincide with a pixel radius on a square grid.
            if nbins is None:
                width = dq
                n_rings = int(np.floor(q_max / dq))
            else:
                n_rings = int(nbins)
                width = q_max / n_rings
            q_edges = width * (np.arange(n_rings + 1) + 0.5)
        elif spacing == "log":
            decades = np.log10(q_max / dq)
            count = int(np.ceil(decades * DEFAULT_LOG_BINS_PER_DECADE)) if nbins is None else int(nbins)
            # Start half a grid step below the fundamental so it is included.
            q_edges = np.geomspace(0.5 * dq, q_max, count + 1)
        else:
            raise ValueError(f"spacing must be 'linear' or 'log', got {spacing!r}")
    q_edges = np.asarray(q_edges, dtype=float)
    if q_edges.ndim != 1 or q_edges.size < 2 or np.any(np.diff(q_edges) <= 0):
        raise ValueError("q_edges must be an increasing 1-D array with at least two entries")
    return q_edges


def area_psd_radial(
    z,
    dx: float,
    dy: float | None = None,
    window="hann",
    nbins: int | None = None,
    spacing: str = "linear",
    q_edges=None,
    detrend="plane",
    max_missing_fraction: float = DEFAULT_MAX_MISSING_FRACTION,
    tile_length: float | None = None,
):
    """Isotropic 2-D PSD ``C(q)`` of a height map in Persson's convention.

    Parameters
    ----------
    z : array_like, shape (nx, ny)
        Height map in m, ``z[ix, iy]``; NaN marks holes.
    dx, dy : float
        Pixel sizes in m along axis 0 and axis 1; ``dy`` defaults to ``dx``.
    window : str or tuple or None, optional
        Window applied separably (outer product of 1-D windows along each
        axis); ``None`` for no taper. Default ``"hann"``.
    nbins : int, optional
        Number of radial bins between the fundamental and ``q_max`` (see
        Notes). Default: one ring per fundamental step for ``"linear"``,
        :data:`DEFAULT_LOG_BINS_PER_DECADE` per decade for ``"log"``.
    spacing : {"linear", "log"}, optional
        Radial bin spacing. Default ``"linear"``, whose rings of width ``dq``
        make ``2 pi * trapz(q C, q)`` a faithful Parseval integral.
    q_edges : array_like, optional
        Explicit bin edges in rad/m; overrides ``nbins`` and ``spacing``.
        A pixel with ``|q|`` in ``(edge[i], edge[i+1]]`` belongs to bin ``i``
        (the same convention as SurfaceTopography).
    detrend : {"plane", "mean", None}, optional
        Trend fitted to the valid pixels and removed first. Default ``"plane"``.
    max_missing_fraction : float, optional
        Raise if more than this fraction of pixels is NaN (of the whole map and
        of every tile). Default 0.1.
    tile_length : float, optional
        Length in m along axis 0 of the tiles whose spectra are averaged (a 2-D
        Welch estimate without overlap beyond what covering the map needs).
        ``None`` (default), or a length not shorter than the map, takes the
        whole map as one tile. See Notes.

    Returns
    -------
    q_radpm : ndarray
        Wavevector magnitude in rad/m: the mean ``|q|`` of the pixels in each
        non-empty bin (empty bins are dropped).
    C_m4 : ndarray
        Radially averaged PSD in m^4.
    info : dict
        ``h_rms2_m2`` (variance of the detrended valid heights),
        ``pixel_sum_m2`` (``sum(C_map) dqx dqy`` over the whole FFT grid),
        ``q_edges_radpm``, ``counts`` (pixels per returned bin),
        ``q_max_radpm``, ``missing_fraction``, ``dq_radpm`` = (dqx, dqy),
        ``tiles`` and ``tile_nx`` (pixels per tile along axis 0; the tile's
        length is ``(tile_nx - 1) dx``). With several
        tiles ``h_rms2_m2`` and ``pixel_sum_m2`` are means over the tiles
        (weighted by their valid pixels for the first) and ``counts`` are
        per tile.

    Notes
    -----
    **Convention.** With ``q`` in rad/m, Persson's PSD is
    ``C(q) = (2 pi)^-2 * integral d^2x <h(x) h(0)> exp(-i q.x)`` so that::

        h_rms^2 = integral d^2q C(q) = 2 pi * integral_0^inf q C(q) dq.

    On the grid, ``C_map = dx dy |FFT2(w h)|^2 / (nx ny mean(w^2) (2 pi)^2)``;
    summing ``C_map dqx dqy`` (``dqx = 2 pi / (nx dx)``) over all pixels gives
    ``mean((w h)^2) / mean(w^2)``, the window-power-corrected variance.
    ``Topography.power_spectrum_from_area`` of SurfaceTopography 1.25 returns
    ``(2 pi)^2`` times this ``C`` (its normalisation omits the ``(2 pi)^-2``).

    **Radial range.** Bins run up to ``q_max = min(pi/dx, pi/dy)``, the
    largest circle inside the FFT grid; the corners beyond it are left out
    of the radial average (``info["pixel_sum_m2"]`` includes them). The
    ``q = 0`` pixel is always excluded.

    **Holes.** After the trend is fitted to the valid pixels, holes are set
    to the fitted plane (zero residual). Zero-filling is equivalent to
    multiplying by a 0/1 mask, so the mask is folded into the window's
    power correction (``mean((w m)^2)`` instead of ``mean(w^2)``); this keeps
    the level of ``C`` unbiased for a stationary surface, at the cost of
    some extra leakage. Compact holes are benign; many isolated one-pixel
    dropouts act like a random mask whose flat spectrum lifts the steep
    high-``q`` tail (2 % scattered dropouts raise the top octave of a
    ``q^-3`` surface by roughly 40 %), so interpolate those before calling
    this function.

    **Tiles.** A long road's map (1e5 x 501 pixels for 100 m at 1 mm) needs
    several full-size float64 and complex temporaries; ``tile_length`` bounds
    them by the tile. Each tile is detrended and windowed on its own, which is
    also what a Welch estimate does; the tiles are equally long and start at
    evenly spaced positions so that they cover the map with the least overlap.
    The tile's fundamental ``2 pi / tile_length`` replaces the map's along
    axis 0; on a road narrower than the tile the radial average below
    ``2 pi / width`` holds only the ``qy = 0`` line anyway.
    """
    arr = np.asarray(z, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"z must be a 2-D grid z[ix, iy]; got shape {arr.shape}")
    if dy is None:
        dy = dx
    if not (dx > 0 and dy > 0):
        raise ValueError(f"dx and dy must be positive, got {dx}, {dy}")
    nx, ny = arr.shape
    valid = np.isfinite(arr)
    missing = 1.0 - valid.mean()
    if not valid.any():
        raise ValueError("area_psd_radial: height map is entirely NaN")
    if missing > max_missing_fraction:
        raise ValueError(
            f"area_psd_radial: {missing:.1%} of pixels are NaN, more than max_missing_fraction="
            f"{max_missing_fraction:.1%}; filling that many holes with a plane would distort the spectrum"
        )

    # Lengths are spans of nodes: a map of nx rows is (nx - 1) dx long, a tile of length L holds
    # L / dx + 1 rows, so a road exactly k tiles long is cut into k tiles.
    if tile_length is not None and not tile_length > 0:
        raise ValueError(f"tile_length must be positive, got {tile_length}")
    if tile_length is None or tile_length >= (nx - 1) * dx * (1.0 - 1e-9):
        tile_nx = nx
    else:
        tile_nx = int(round(tile_length / dx)) + 1
        if tile_nx < MIN_SEGMENT_SAMPLES:
            raise ValueError(f"tiles of {tile_nx} pixels are too short (need >= {MIN_SEGMENT_SAMPLES})")
    n_tiles = 1 if tile_nx >= nx else int(np.ceil((nx - 1) / (tile_nx - 1) - 1e-9))
    starts = np.round(np.linspace(0, nx - tile_nx, n_tiles)).astype(int)

    dqx = _TWO_PI / (tile_nx * dx)
    dqy = _TWO_PI / (ny * dy)
    q_max = np.pi * min(1.0 / dx, 1.0 / dy)
    q_edges = _radial_edges(dqx, dqy, q_max, nbins, spacing, q_edges)
    nb = q_edges.size - 1

    win = _window_name(window)
    w2d = np.outer(_signal().get_window(win, tile_nx), _signal().get_window(win, ny))
    qx = _TWO_PI * np.fft.fftfreq(tile_nx, dx)
    qy = _TWO_PI * np.fft.fftfreq(ny, dy)
    flat_q = np.hypot(qx[:, None], qy[None, :]).ravel()
    sel = (flat_q > q_edges[0]) & (flat_q <= q_edges[-1]) & (flat_q > 0)
    idx = np.searchsorted(q_edges, flat_q[sel], side="left") - 1
    counts = np.bincount(idx, minlength=nb)
    sum_q = np.bincount(idx, weights=flat_q[sel], minlength=nb)

    sum_C = np.zeros(nb)
    pixel_sum = 0.0
    sq_sum = 0.0
    n_valid = 0
    for s0 in starts:
        tile = arr[s0 : s0 + tile_nx]
        tile_valid = valid[s0 : s0 + tile_nx]
        if n_tiles > 1:
            tile_missing = 1.0 - tile_valid.mean()
            if tile_missing > max_missing_fraction:
                raise ValueError(
                    f"area_psd_radial: {tile_missing:.1%} of the pixels of the tile at rows "
                    f"{s0}..{s0 + tile_nx - 1} are NaN, more than max_missing_fraction="
                    f"{max_missing_fraction:.1%}; fill the holes or use longer tiles"
                )
        resid = _remove_plane(tile, tile_valid, dx, dy, detrend)
        resid = np.where(tile_valid, resid, 0.0)
        sq_sum += float(np.sum(resid[tile_valid] ** 2))
        n_valid += int(tile_valid.sum())
        taper = w2d * tile_valid
        power_corr = np.mean(taper**2)
        F = np.fft.fft2(resid * taper)
        C_map = dx * dy * np.abs(F) ** 2 / (tile_nx * ny * power_corr * _TWO_PI**2)
        del F
        pixel_sum += float(C_map.sum() * dqx * dqy)
        sum_C += np.bincount(idx, weights=C_map.ravel()[sel], minlength=nb)
    sum_C /= n_tiles

    nonempty = counts > 0
    q_out = sum_q[nonempty] / counts[nonempty]
    C_out = sum_C[nonempty] / counts[nonempty]

    info = {
        "h_rms2_m2": sq_sum / n_valid,
        "pixel_sum_m2": pixel_sum / n_tiles,
        "q_edges_radpm": q_edges,
        "counts": counts[nonempty],
        "q_max_radpm": float(q_max),
        "missing_fraction": float(missing),
        "dq_radpm": (dqx, dqy),
        "tiles": n_tiles,
        "tile_nx": tile_nx,
    }
    return q_out, C_out, info
