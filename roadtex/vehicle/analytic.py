"""Closed-form response of the linear two-degree-of-freedom quarter car.

Equations (heights from static equilibrium, road input ``z_r``)::

    m_s z_s'' = -k (z_s - z_u) - c (z_s' - z_u')
    m_u z_u'' =  k (z_s - z_u) + c (z_s' - z_u') - k_t (z_u - z_r) - c_t (z_u' - z_r')

For ``z_r = Re(Z_r e^{i w t})`` the steady state is ``z = Re(H(w) Z_r e^{i w t})``
with ``H`` from the 2 x 2 complex system below. Used to validate the
pybullet quarter car on a small sinusoidal road, and as the reference of the
IRI's golden car (ASTM E1926 uses the same model, normalised by ``m_s``).
"""

from __future__ import annotations

import numpy as np


def quarter_car_frf(freq_hz, m_s: float, m_u: float, k: float, c: float, k_t: float, c_t: float = 0.0):
    """Complex transfer functions from road height to sprung and unsprung height.

    Parameters
    ----------
    freq_hz : float or ndarray
        Excitation frequency, Hz.
    m_s, m_u : float
        Sprung and unsprung mass, kg.
    k, c : float
        Suspension stiffness (N/m) and damping (N s/m).
    k_t, c_t : float
        Tyre vertical stiffness (N/m) and damping (N s/m).

    Returns
    -------
    h_s, h_u : ndarray of complex
        ``Z_s / Z_r`` and ``Z_u / Z_r``.
    """
    if min(m_s, m_u, k, k_t) <= 0 or c < 0 or c_t < 0:
        raise ValueError("masses and stiffnesses must be positive and dampings non-negative")
    w = 2 * np.pi * np.asarray(freq_hz, dtype=np.float64)
    s = 1j * w
    a11 = m_s * s**2 + c * s + k
    a12 = -(c * s + k)
    a22 = m_u * s**2 + (c + c_t) * s + k + k_t
    rhs_u = c_t * s + k_t
    det = a11 * a22 - a12 * a12
    h_u = a11 * rhs_u / det
    h_s = -a12 * rhs_u / det
    return h_s, h_u


def natural_frequencies_hz(m_s: float, m_u: float, k: float, k_t: float) -> tuple[float, float]:
    """Undamped body and wheel-hop frequencies, Hz (eigenvalues of the 2 x 2 system)."""
    M = np.diag([m_s, m_u])
    K = np.array([[k, -k], [-k, k + k_t]])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    return float(np.sqrt(w2[0]) / (2 * np.pi)), float(np.sqrt(w2[1]) / (2 * np.pi))
