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
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

__all__ = ["PsdExtension"]

#: Nodes per decade of the continued band (the PSD is interpolated log-log between nodes).
NODES_PER_DECADE = 20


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
    """

    lambda_min_m: float
    from_wavelength_m: float
    fit_decades: float = 0.5
    hurst_bounds: tuple = (0.0, 1.0)

    def __post_init__(self):
        for name in ("lambda_min_m", "from_wavelength_m", "fit_decades"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, numbers.Real) and math.isfinite(v) and v > 0):
                raise ValueError(f"PSD extension parameter {name} must be a positive number, got {v!r}")
        lo, hi = self.hurst_bounds
        if not 0 <= lo <= hi <= 1:
            raise ValueError(f"PSD extension hurst_bounds must lie in [0, 1] in order, got {self.hurst_bounds!r}")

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
        H = self.hurst(q, C)
        q_end = 2.0 * math.pi / self.from_wavelength_m
        q1 = 2.0 * math.pi / self.lambda_min_m
        keep = q <= min(q_end, q1)
        q_kept, C_kept = q[keep], C[keep]
        if q1 <= q_end or q_kept.size == 0:
            return q_kept, C_kept, H
        q_last, C_last = q_kept[-1], C_kept[-1]
        n = max(2, int(math.ceil(math.log10(q1 / q_last) * NODES_PER_DECADE)) + 1)
        q_new = np.geomspace(q_last, q1, n)[1:]
        C_new = C_last * (q_new / q_last) ** (-2.0 * (1.0 + H))
        return np.concatenate([q_kept, q_new]), np.concatenate([C_kept, C_new]), H
