"""Forced response of the infinite periodic track: receptances and decay rates.

Per frequency, the cell's dynamic stiffness D = K(1 + i eta) + i omega C - omega^2 M is
condensed to its boundary sections, D = [[D_LL, D_LR], [D_RL, D_RR]]. With the state
s_k = [q_k; p_k] at section k (displacements; force of the left part on the right part)
    q_{k+1} = D_LR^-1 (-p_k - D_LL q_k),   p_{k+1} = D_RL q_k + D_RR q_{k+1}
gives the transfer matrix T. Its eigenvectors with |lambda| < 1 are waves decaying to the
right (Phi), those with |lambda| > 1 decay to the left (Psi). A semi-infinite track seen
from its end has the dynamic stiffness K_right = Phi_p Phi_q^-1, K_left = -Psi_p Psi_q^-1,
so the receptance at a section of the infinite track is (K_left + K_right)^-1, and the
response m cells away is Phi_q Lambda^m Phi_q^-1 q_0 (D. J. Mead, J. Sound Vib. 27 (1973)
235-260; B. R. Mace, D. Duhamel, J. Sound Vib. 284 (2005) 205-227 for the wave basis).

Decay rate (EN 15461:2008 style): from the transfer receptances to sections 0..M away,
  DR = 4.343 / sum_m (|H_m|^2 / |H_0|^2) * dx_m   (dB/m),
and from the least-attenuated Floquet wave DR = -20 log10 |lambda|_max / L_cell.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..signal.bands import band_set
from .blas import single_blas_thread
from .cell import Cell, build_cell
from .description import Track


def _condensed(cell: Cell, omega: float) -> np.ndarray:
    d = cell.dynamic_stiffness(omega)
    b = np.concatenate([cell.left, cell.right])
    i = cell.interior
    if i.size == 0:
        return d[np.ix_(b, b)]
    dbi = d[np.ix_(b, i)]
    return d[np.ix_(b, b)] - dbi @ np.linalg.solve(d[np.ix_(i, i)], d[np.ix_(i, b)])


@dataclass
class Waves:
    """Right-going (decaying to +x) Floquet waves of the cell at one frequency."""

    lam: np.ndarray          # (n,) propagation factors, |lam| < 1
    phi_q: np.ndarray        # (n, n) displacement parts
    k_right: np.ndarray      # semi-infinite stiffness to the right
    k_left: np.ndarray       # semi-infinite stiffness to the left


def waves(cell: Cell, omega: float) -> Waves:
    n = cell.left.size
    d = _condensed(cell, omega)
    dll, dlr, drl, drr = d[:n, :n], d[:n, n:], d[n:, :n], d[n:, n:]
    inv = np.linalg.inv(dlr)
    t = np.block([[-inv @ dll, -inv], [drl - drr @ inv @ dll, -drr @ inv]])
    lam, vec = np.linalg.eig(t)
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    right, left = slice(0, n), slice(n, 2 * n)
    phi_q, phi_p = vec[:n, right], vec[n:, right]
    psi_q, psi_p = vec[:n, left], vec[n:, left]
    k_right = phi_p @ np.linalg.inv(phi_q)
    k_left = -psi_p @ np.linalg.inv(psi_q)
    return Waves(lam[right], phi_q, k_right, k_left)


@dataclass(frozen=True)
class Receptance:
    """Rail receptance (m/N, complex) versus frequency (Hz) at one section."""

    frequencies_hz: np.ndarray
    values_m_n: np.ndarray
    position: str


def rail_receptance(track: Track, frequencies_hz, position: str = "midspan",
                    elements_per_bay: int = 8) -> Receptance:
    """Vertical point receptance of the rail on the infinite track at mid-span or a support."""
    cell = build_cell(track, "midspan" if position == "midspan" else "support", elements_per_bay)
    f = np.asarray(frequencies_hz, dtype=float)
    out = np.empty(f.size, complex)
    with single_blas_thread():
        for j, fj in enumerate(f):
            wv = waves(cell, 2 * np.pi * fj)
            out[j] = np.linalg.inv(wv.k_left + wv.k_right)[0, 0]
    return Receptance(f, out, position)


def transfer_receptances(track: Track, frequency_hz: float, n_cells: int,
                         position: str = "midspan", elements_per_bay: int = 8) -> np.ndarray:
    """Rail receptances (m/N) at sections 0..n_cells cells from a unit vertical load at 0."""
    cell = build_cell(track, "midspan" if position == "midspan" else "support", elements_per_bay)
    wv = waves(cell, 2 * np.pi * frequency_hz)
    q0 = np.linalg.inv(wv.k_left + wv.k_right)[:, 0]
    a = np.linalg.solve(wv.phi_q, q0)
    return np.array([(wv.phi_q @ (wv.lam ** m * a))[0] for m in range(n_cells + 1)])


def decay_rate_db_m(track: Track, frequencies_hz, method: str = "floquet",
                    n_cells: int = 60, elements_per_bay: int = 8) -> np.ndarray:
    """Rail decay rate, dB/m: "floquet" (least-attenuated wave) or "en15461" (forced response).

    The forced response is taken at mid-span sections m = 0..n_cells cells from the load
    (EN 15461:2008 sums over measured positions in the same way).
    """
    f = np.asarray(frequencies_hz, dtype=float)
    out = np.empty(f.size)
    cell = build_cell(track, "midspan", elements_per_bay)
    for j, fj in enumerate(f):
        if method == "floquet":
            wv = waves(cell, 2 * np.pi * fj)
            out[j] = -20 * np.log10(np.abs(wv.lam).max()) / cell.length_m
        elif method == "en15461":
            h = transfer_receptances(track, fj, n_cells, "midspan", elements_per_bay)
            ratio = np.abs(h) ** 2 / np.abs(h[0]) ** 2
            out[j] = 4.343 / (np.sum(ratio) * cell.length_m)
        else:
            raise ValueError(f"method must be 'floquet' or 'en15461', got {method!r}")
    return out


def decay_rate_third_octave(track: Track, f_low_hz: float = 50.0, f_high_hz: float = 5000.0,
                            points_per_band: int = 5, n_cells: int = 60,
                            elements_per_bay: int = 8):
    """EN 15461-style decay rate per 1/3-octave band: (band mid-frequencies Hz, dB/m).

    In each band |H_m|^2 is averaged over ``points_per_band`` log-spaced frequencies at
    every section m before the sum DR = 4.343 / sum_m (<|H_m|^2> / <|H_0|^2>) dx, as the
    standard averages the band-filtered transfer functions.
    """
    bands = band_set(f_low_hz, f_high_hz)
    cell_len = build_cell(track, "midspan", elements_per_bay).length_m
    out = np.empty(len(bands))
    with single_blas_thread():
        for b, (lo, hi) in enumerate(zip(bands.lower_hz, bands.upper_hz)):
            power = np.zeros(n_cells + 1)
            for f in np.geomspace(lo, hi, points_per_band + 2)[1:-1]:
                power += np.abs(transfer_receptances(track, f, n_cells, "midspan",
                                                     elements_per_bay)) ** 2
            out[b] = 4.343 / (np.sum(power / power[0]) * cell_len)
    return bands.mid_hz, out
