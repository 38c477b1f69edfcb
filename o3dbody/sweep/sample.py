"""Contour sampling (paper section 3.2, fig. 8): each section's vertices
by quadrant and arc length."""

from __future__ import annotations

import numpy as np

from ..wireframe.model import ANGLES, THETA, WireSection

__all__ = ["sample_section", "sample_plain"]

_THG = np.concatenate((THETA, [2.0 * np.pi]))


def sample_section(s: WireSection, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrant / arc-length sampling of one section (fig. 8).

    Parameters
    ----------
    s : WireSection
    n : int
        Multiple of 4.

    Returns
    -------
    ring : (n, 3) float64
        Vertex ``q * n/4 + i`` is at arc fraction ``i / (n/4)`` of quadrant q
        (from axis q towards axis q+1).
    ends : (len(s.split), 3) float64
        For each split axis, the end of the arc before it.
    """
    k = n // 4
    r = s.radius
    rr = np.concatenate((r, r[:1]))
    thg = _THG
    out = np.empty((n, 2))
    ends = {}
    for q in range(4):
        t0 = float(s.axes[q, 1])
        t1 = float(s.axes[(q + 1) % 4, 0])
        while t1 <= t0:
            t1 += 2 * np.pi
        g0 = int(np.floor(t0 / (2 * np.pi / ANGLES))) + 1
        g1 = int(np.ceil(t1 / (2 * np.pi / ANGLES))) - 1
        grid = np.arange(g0, g1 + 1) * (2 * np.pi / ANGLES)
        th = np.concatenate(([t0], grid[(grid > t0) & (grid < t1)], [t1]))
        rad = np.interp(np.mod(th, 2 * np.pi), thg, rr)
        x, y = rad * np.cos(th), rad * np.sin(th)
        seg = np.hypot(np.diff(x), np.diff(y))
        cum = np.concatenate(([0.0], np.cumsum(seg)))
        tgt = cum[-1] * np.arange(k) / k
        out[q * k:(q + 1) * k, 0] = np.interp(tgt, cum, x)
        out[q * k:(q + 1) * k, 1] = np.interp(tgt, cum, y)
        nq = (q + 1) % 4
        if nq in s.split:
            ends[nq] = (x[-1], y[-1])
    ring = s.centre + out[:, :1] * s.u + out[:, 1:] * s.v
    e = np.array([ends[q] for q in s.split]).reshape(-1, 2)
    end3 = s.centre + e[:, :1] * s.u + e[:, 1:] * s.v
    return ring, end3


def sample_plain(secs: list, n: int) -> np.ndarray:
    """:func:`sample_section` for many sections with ordinary axes at once
    (their quadrant arcs are fixed runs of the radial samples)."""
    k = n // 4
    q4 = ANGLES // 4
    R = np.stack([s.radius for s in secs])                     # (S, A)
    R = np.concatenate([R, R[:, :1]], axis=1)                  # (S, A+1)
    x = R * np.cos(_THG)
    y = R * np.sin(_THG)
    out = np.empty((len(secs), n, 2))
    frac = np.arange(k) / k
    for q in range(4):
        xs, ys = x[:, q * q4:(q + 1) * q4 + 1], y[:, q * q4:(q + 1) * q4 + 1]
        seg = np.hypot(np.diff(xs, axis=1), np.diff(ys, axis=1))
        cum = np.concatenate([np.zeros((len(secs), 1)), np.cumsum(seg, axis=1)], axis=1)
        tgt = cum[:, -1:] * frac[None, :]                      # (S, k)
        j = (cum[:, None, :] <= tgt[:, :, None]).sum(-1) - 1   # (S, k)
        j = np.clip(j, 0, q4 - 1)
        r_ = np.arange(len(secs))[:, None]
        c0, c1 = cum[r_, j], cum[r_, j + 1]
        w = np.where(c1 > c0, (tgt - c0) / np.maximum(c1 - c0, 1e-300), 0.0)
        out[:, q * k:(q + 1) * k, 0] = xs[r_, j] + w * (xs[r_, j + 1] - xs[r_, j])
        out[:, q * k:(q + 1) * k, 1] = ys[r_, j] + w * (ys[r_, j + 1] - ys[r_, j])
    C = np.stack([s.centre for s in secs])[:, None, :]
    U = np.stack([s.u for s in secs])[:, None, :]
    W = np.stack([s.v for s in secs])[:, None, :]
    return C + out[:, :, :1] * U + out[:, :, 1:] * W
