"""Self-affine continuation of a measured texture spectrum below the scanner's resolution.

A triangulation laser with a 0.12 mm step and a spot of about that diameter
sees no texture shorter than a few tenths of a millimetre, while hysteresis
friction keeps growing with the short-wavelength cut-off (Persson 2001;
notes/friction.md: from 0.12 to 0.24 mm sampling ``mu`` can fall by a
quarter). The standard remedy (Persson 2006; Genovese et al. 2019) continues
the spectrum as a power law ``C(q) ~ q^(-2(1 + H))`` from where the
measurement is still trusted up to a short-wavelength limit
``q1 = 2 pi / lambda_min``, which is itself a fitting parameter.

:class:`PsdExtension` does that per window: the Hurst exponent from a
log-log least-squares fit of the measured ``C(q)`` over ``fit_decades``
below the trusted end ``2 pi / from_wavelength_m`` (clipped to
``hurst_bounds``: a steeper tail there is the spot's blur, not the texture),
the measured nodes kept up to the trusted end, the power law beyond.

Per window or per surface
-------------------------
The tail a window's own spectrum shows over half a decade next to the
resolution limit is a few rings of a 32 x 20 mm footprint: its level and
slope scatter from window to window, and a window over a sett's arris or a
joint carries the macro feature's power into it. Continued per window, that
scatter is multiplied into the friction estimate (on the study's concrete
the continued estimate's spread along the run grew tenfold, to 0.035,
while the unextended one's is 0.006). Texture below the resolution is a
property of the surface's material (the aggregate's micro texture), so
:meth:`PsdExtension.for_surface` continues every window with one tail, the
surface's: the level at the trusted end and the Hurst exponent of the
median log spectrum over the surface's windows (:func:`surface_tail`).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import warnings

import numpy as np

__all__ = ["TAILS", "PsdExtension", "surface_tail"]

#: Nodes per decade of the continued band (the PSD is interpolated log-log between nodes).
NODES_PER_DECADE = 20
#: Where the continuation's level and exponent come from: each window's own tail, or the surface's.
TAILS = ("surface", "window")


@dataclasses.dataclass(frozen=True)
class PsdExtension:
    """Continue a window PSD self-affinely from ``from_wavelength_m`` down to ``lambda_min_m``.

    Attributes
    ----------
    lambda_min_m : float
        Shortest wavelength of the continued spectrum (``q1 = 2 pi / lambda_min_m``).
    from_wavelength_m : float
        Shortest wavelength the measurement is trusted at; the continuation starts there.
    fit_decades : float
        Band of ``q`` below the trusted end the Hurst exponent is fitted on.
    hurst_bounds : tuple of float
        Range the fitted exponent is clipped to.
    tail : tuple of float, optional
        ``(C_end_m4, H)``: one continuation for every window, the law
        ``C_end (q / q_end)^(-2(1 + H))`` with ``q_end = 2 pi /
        from_wavelength_m`` (:func:`surface_tail`); None continues each
        window from its own last node with its own exponent.
    """

    lambda_min_m: float
    from_wavelength_m: float
    fit_decades: float = 0.5
    hurst_bounds: tuple = (0.0, 1.0)
    tail: tuple | None = None

    def __post_init__(self):
        for name in ("lambda_min_m", "from_wavelength_m", "fit_decades"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, numbers.Real) and math.isfinite(v) and v > 0):
                raise ValueError(f"PSD extension parameter {name} must be a positive number, got {v!r}")
        lo, hi = self.hurst_bounds
        if not 0 <= lo <= hi <= 1:
            raise ValueError(f"PSD extension hurst_bounds must lie in [0, 1] in order, got {self.hurst_bounds!r}")
        if self.tail is not None:
            ok = isinstance(self.tail, tuple) and len(self.tail) == 2 and all(
                isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) for v in self.tail)
            if not ok or self.tail[0] <= 0 or not lo <= self.tail[1] <= hi:
                raise ValueError("PSD extension tail must be (C_end_m4 > 0, H within hurst_bounds), got "
                                 f"{self.tail!r}")

    @classmethod
    def for_surface(cls, lambda_min_m: float, from_wavelength_m: float, q_radpm, C_windows_m4,
                    fit_decades: float = 0.5, hurst_bounds: tuple = (0.0, 1.0)) -> PsdExtension:
        """The continuation with the surface's tail (:func:`surface_tail` of the windows' spectra)."""
        probe = cls(lambda_min_m, from_wavelength_m, fit_decades, hurst_bounds)
        return dataclasses.replace(probe, tail=surface_tail(q_radpm, C_windows_m4, probe))

    def hurst(self, q_radpm, C_m4) -> float:
        """The Hurst exponent of ``C ~ q^(-2(1 + H))`` fitted below the trusted end (clipped)."""
        q, C = np.asarray(q_radpm, dtype=np.float64), np.asarray(C_m4, dtype=np.float64)
        q_end = 2.0 * math.pi / self.from_wavelength_m
        use = (q <= q_end) & (q >= q_end * 10.0 ** -self.fit_decades) & (C > 0)
        if use.sum() < 3:
            raise ValueError(f"fewer than three PSD nodes within {self.fit_decades} decades below "
                             f"{self.from_wavelength_m * 1e3:.3g} mm to fit a Hurst exponent on")
        slope = np.polyfit(np.log(q[use]), np.log(C[use]), 1)[0]
        return float(np.clip(-slope / 2.0 - 1.0, *self.hurst_bounds))

    def extend(self, q_radpm, C_m4) -> tuple[np.ndarray, np.ndarray, float]:
        """``(q, C, H)``: the measured nodes up to the trusted end, then the power law to ``q1``.

        With ``lambda_min_m`` at or above the trusted wavelength the spectrum
        is only cut at ``2 pi / lambda_min_m`` (no continuation).
        """
        q, C = np.asarray(q_radpm, dtype=np.float64), np.asarray(C_m4, dtype=np.float64)
        H = self.hurst(q, C) if self.tail is None else float(self.tail[1])
        q_end = 2.0 * math.pi / self.from_wavelength_m
        q1 = 2.0 * math.pi / self.lambda_min_m
        keep = q <= min(q_end, q1)
        q_kept, C_kept = q[keep], C[keep]
        if q1 <= q_end or q_kept.size == 0:
            return q_kept, C_kept, H
        q_last, C_last = q_kept[-1], C_kept[-1]
        n = max(2, int(math.ceil(math.log10(q1 / q_last) * NODES_PER_DECADE)) + 1)
        q_new = np.geomspace(q_last, q1, n)[1:]
        if self.tail is None:
            C_new = C_last * (q_new / q_last) ** (-2.0 * (1.0 + H))
        else:
            C_new = float(self.tail[0]) * (q_new / q_end) ** (-2.0 * (1.0 + H))
        return np.concatenate([q_kept, q_new]), np.concatenate([C_kept, C_new]), H


def surface_tail(q_radpm, C_windows_m4, extension: PsdExtension) -> tuple[float, float]:
    """``(C_end_m4, H)``: the surface's spectrum at the trusted end and its Hurst exponent.

    From the median over windows of ``log C`` at every node (a window over a
    joint or an arris does not move a median), with the exponent fitted as
    :meth:`PsdExtension.hurst` does and the level interpolated log-log at
    ``q_end = 2 pi / from_wavelength_m``.

    Parameters
    ----------
    q_radpm : array_like, shape (m,)
        The windows' common nodes, rad/m.
    C_windows_m4 : array_like, shape (n, m)
        One spectrum per window, m^4; rows with a NaN or no positive node are
        left out, a node <= 0 is an empty ring.
    extension : PsdExtension
        Gives the trusted end, the fit band and the exponent's bounds.

    Raises
    ------
    ValueError
        No usable window, or the median spectrum does not reach the trusted end.
    """
    q = np.asarray(q_radpm, dtype=np.float64)
    C = np.atleast_2d(np.asarray(C_windows_m4, dtype=np.float64))
    if C.shape[1] != q.size:
        raise ValueError(f"surface tail: {C.shape[1]} PSD nodes per window for {q.size} wavenumbers")
    rows = np.all(np.isfinite(C), axis=1) & np.any(C > 0, axis=1)
    if not rows.any():
        raise ValueError("surface tail: no window with a finite spectrum")
    logC = np.where(C[rows] > 0, np.log(np.where(C[rows] > 0, C[rows], 1.0)), np.nan)
    with warnings.catch_warnings():
        # A node empty in every window is left out below, not warned about.
        warnings.simplefilter("ignore", RuntimeWarning)
        median = np.nanmedian(logC, axis=0)
    use = np.isfinite(median)
    q_end = 2.0 * math.pi / extension.from_wavelength_m
    if not use.any() or q[use].max() < q_end or q[use].min() > q_end:
        raise ValueError(f"surface tail: the windows' median spectrum does not reach the trusted end "
                         f"{extension.from_wavelength_m * 1e3:.3g} mm")
    H = extension.hurst(q[use], np.exp(median[use]))
    C_end = float(np.exp(np.interp(math.log(q_end), np.log(q[use]), median[use])))
    return C_end, H
