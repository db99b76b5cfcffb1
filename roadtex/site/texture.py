"""Self-affine micro texture that can be evaluated anywhere, at any resolution.

The texture is a spectral-representation random field: a sum of cosine modes
whose wave vectors are spread log-uniformly in |q| and uniformly in direction,
with amplitudes drawn from the isotropic PSD (Persson convention,
h_rms^2 = 2 pi * integral q C(q) dq)::

    C(q) = C0                          q_min <= q < q_r   (roll-off plateau)
    C(q) = C0 (q / q_r)^(-2 (1 + H))   q_r <= q <= q1      (self-affine)

Because it is a closed-form function of (x, y), a 1 mm macro map and a
0.12 mm laser patch of the same place see the same surface, and no 5 m map is
ever allocated at 0.12 mm. Evaluating at step ``dx`` keeps only modes with
wavelength of at least ``2 dx`` (a sampling instrument with a footprint of
about one cell cannot see shorter waves; keeping them would alias).
"""

from __future__ import annotations

import dataclasses

import numpy as np

# Plateau below the roll-off: two octaves of long waves with flat PSD, enough for the
# texture rms to converge without a hard edge in the spectrum.
_PLATEAU_OCTAVES = 2.0
# Points evaluated per chunk: bounds the temporary (points x modes) array at ~100 MB.
_CHUNK_ELEMENTS = 12_000_000


@dataclasses.dataclass(frozen=True)
class TextureSpec:
    """Parameters of a self-affine texture.

    Attributes
    ----------
    rms_m : float
        Root-mean-square height of the full band.
    hurst : float
        Hurst exponent H (0 < H < 1).
    rolloff_wavelength_m : float
        Wavelength lambda_r = 2 pi / q_r where the self-affine range starts.
    cutoff_wavelength_m : float
        Shortest wavelength lambda_1 = 2 pi / q1 in the texture.
    annuli_per_octave : int
        Resolution of the spectral representation in |q|.
    modes_per_annulus : int
        Directions sampled per annulus (isotropy).
    """

    rms_m: float
    hurst: float
    rolloff_wavelength_m: float
    cutoff_wavelength_m: float
    annuli_per_octave: int = 6
    modes_per_annulus: int = 6

    def __post_init__(self):
        if not 0 < self.hurst < 1:
            raise ValueError(f"hurst must lie in (0, 1), got {self.hurst}")
        if not self.cutoff_wavelength_m < self.rolloff_wavelength_m:
            raise ValueError("cutoff_wavelength_m must be shorter than rolloff_wavelength_m")
        if self.rms_m < 0:
            raise ValueError("rms_m must be non-negative")


def isotropic_psd(q: np.ndarray, spec: TextureSpec, c0: float = 1.0) -> np.ndarray:
    """Shape of the isotropic PSD C(q) in m^4 for plateau level ``c0``."""
    q = np.asarray(q, dtype=np.float64)
    qr = 2 * np.pi / spec.rolloff_wavelength_m
    q1 = 2 * np.pi / spec.cutoff_wavelength_m
    qmin = qr / 2**_PLATEAU_OCTAVES
    c = np.where(q < qr, c0, c0 * (q / qr) ** (-2 * (1 + spec.hurst)))
    return np.where((q >= qmin) & (q <= q1), c, 0.0)


class SelfAffineTexture:
    """A seeded, deterministic texture field h(x, y) in metres.

    Parameters
    ----------
    spec : TextureSpec
    rng : numpy.random.Generator
        Source of wave-vector directions, magnitudes and phases.
    """

    def __init__(self, spec: TextureSpec, rng: np.random.Generator):
        self.spec = spec
        qr = 2 * np.pi / spec.rolloff_wavelength_m
        q1 = 2 * np.pi / spec.cutoff_wavelength_m
        qmin = qr / 2**_PLATEAU_OCTAVES
        n_ann = int(np.ceil(np.log2(q1 / qmin) * spec.annuli_per_octave))
        edges = qmin * (q1 / qmin) ** (np.arange(n_ann + 1) / n_ann)
        # Variance in each annulus, 2 pi * integral q C dq, integrated finely so that the
        # discrete representation carries the exact band variance.
        fine = np.geomspace(edges[0], edges[-1], 64 * n_ann + 1)
        cum = np.concatenate([[0.0], np.cumsum(np.diff(fine) * 0.5 * (
            (fine[1:] * isotropic_psd(fine[1:], spec)) + (fine[:-1] * isotropic_psd(fine[:-1], spec))))])
        var_shape = np.diff(np.interp(edges, fine, cum)) * 2 * np.pi
        self.c0 = spec.rms_m**2 / var_shape.sum() if var_shape.sum() > 0 else 0.0
        var_ann = var_shape * self.c0
        m = spec.modes_per_annulus
        u = rng.random((n_ann, m))
        qmag = edges[:-1, None] * (edges[1:, None] / edges[:-1, None]) ** u
        # Stratified directions: each annulus covers the half circle evenly (cos is even in q).
        theta = (np.arange(m)[None, :] + rng.random((n_ann, m))) * np.pi / m
        self.qx = (qmag * np.cos(theta)).ravel()
        self.qy = (qmag * np.sin(theta)).ravel()
        self.q = qmag.ravel()
        self.amp = np.repeat(np.sqrt(2.0 * var_ann / m), m)
        self.phase = rng.random(self.q.size) * 2 * np.pi

    @property
    def n_modes(self) -> int:
        return self.q.size

    def band_rms(self, min_wavelength_m: float | None = None) -> float:
        """Expected rms of the modes evaluated for a given shortest wavelength."""
        keep = self._keep(min_wavelength_m)
        return float(np.sqrt(0.5 * np.sum(self.amp[keep] ** 2)))

    def _keep(self, min_wavelength_m):
        if min_wavelength_m is None:
            return np.ones(self.q.size, dtype=bool)
        return self.q <= 2 * np.pi / min_wavelength_m

    def heights(self, x: np.ndarray, y: np.ndarray, min_wavelength_m: float | None = None) -> np.ndarray:
        """Texture heights at points (x, y) in metres.

        Parameters
        ----------
        x, y : array_like
            Coordinates in metres, broadcast together.
        min_wavelength_m : float, optional
            Drop modes shorter than this (use twice the sampling step).
        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        keep = self._keep(min_wavelength_m)
        qx, qy, amp, ph = self.qx[keep], self.qy[keep], self.amp[keep], self.phase[keep]
        flat_x, flat_y = x.ravel(), y.ravel()
        out = np.zeros(flat_x.size)
        if qx.size == 0 or self.c0 == 0:
            return out.reshape(x.shape)
        step = max(1, _CHUNK_ELEMENTS // qx.size)
        for i in range(0, flat_x.size, step):
            arg = np.outer(flat_x[i:i + step], qx)
            arg += np.outer(flat_y[i:i + step], qy)
            arg += ph
            out[i:i + step] = np.cos(arg) @ amp
        return out.reshape(x.shape)

    def heights_grid(self, x: np.ndarray, y: np.ndarray, min_wavelength_m: float | None = None) -> np.ndarray:
        """Texture on the grid ``x[:, None], y[None, :]`` (same values as :meth:`heights`).

        A mode factorises over a grid, cos(qx x + qy y + p) = Re(e^{i(qx x + p)} e^{i qy y}),
        so the whole grid is one complex matrix product: orders of magnitude cheaper than
        evaluating every point.
        """
        x = np.asarray(x, dtype=np.float64).ravel()
        y = np.asarray(y, dtype=np.float64).ravel()
        keep = self._keep(min_wavelength_m)
        if not keep.any() or self.c0 == 0:
            return np.zeros((x.size, y.size))
        a = np.exp(1j * (np.outer(x, self.qx[keep]) + self.phase[keep])) * self.amp[keep]
        b = np.exp(1j * np.outer(y, self.qy[keep]))
        return (a @ b.T).real
