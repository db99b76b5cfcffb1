"""A virtual road profilometer: a regular height scan of a section, written as OpenCRG.

Model: heights sampled at the scan step (waves shorter than two steps are
averaged away by the spot), additive white height noise, and dropouts where
the surface is steeper than the optics can see (joint walls, sett arrises),
which real triangulation scanners return as missing values.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadtex.site.sections import Section


@dataclasses.dataclass(frozen=True)
class ProfilometerSpec:
    dx_m: float
    noise_rms_m: float
    dropout_slope_deg: float
    dropout_probability: float


def scan(section: Section, spec: ProfilometerSpec, rng: np.random.Generator):
    """Scan a section.

    Returns
    -------
    x, y : ndarray
        Node positions in metres.
    measured : ndarray
        Heights with noise and dropouts (NaN).
    true : ndarray
        Noise-free heights at the same nodes (ground truth).
    labels : ndarray
        Surface labels at the nodes.
    """
    x, y, z_true, labels = section.grid(spec.dx_m)
    gx, gy = np.gradient(z_true, spec.dx_m, spec.dx_m)
    slope = np.degrees(np.arctan(np.hypot(gx, gy)))
    lost = (slope > spec.dropout_slope_deg) & (rng.random(z_true.shape) < spec.dropout_probability)
    z = z_true + spec.noise_rms_m * rng.standard_normal(z_true.shape)
    z[lost] = np.nan
    return x, y, z, z_true, labels
