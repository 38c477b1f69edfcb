"""Small vector helpers every stage shares: unit vectors, the 3-vector cross
product, the paper's section plane basis, rotations and slerp, line fits.

All take and return float64 numpy arrays; none keeps state.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "X", "Y", "Z",
    "unit", "as_unit", "unit_rows", "cross3", "plane_basis",
    "rotate", "rotvec_to_matrix", "matrix_to_rotvec", "slerp_dirs", "slerp_frame",
    "line_fit", "closest_between_lines", "dome_vertex",
]

#: The internal frame's axes: X = subject's left, Y = up, Z = front.
X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
Z = np.array([0.0, 0.0, 1.0])

#: Below this squared length the cross product with a reference axis is
#: degenerate (the normal is parallel to it) and the next axis is used.
_PARALLEL = 1e-10


def unit(v) -> np.ndarray:
    """``v / |v|``; a zero vector is returned as it is.

    Parameters
    ----------
    v : (3,) array_like

    Returns
    -------
    (3,) float64 array
    """
    v = np.asarray(v, float)
    n = np.sqrt(v @ v)
    return v / n if n > 0 else v


def as_unit(v, name: str = "normal") -> np.ndarray:
    """A user-given direction as a unit 3-vector, or ValueError naming it.

    Parameters
    ----------
    v : array_like of 3 finite numbers, not all zero
    name : str
        The argument's name, for the message.
    """
    n = np.asarray(v, dtype=np.float64).reshape(-1)
    if n.shape != (3,) or not np.isfinite(n).all():
        raise ValueError(f"{name} must be a finite 3-vector, got {v!r}")
    length = np.sqrt(n @ n)
    if length == 0.0:
        raise ValueError(f"{name} must be non-zero")
    return n / length


def unit_rows(a: np.ndarray) -> np.ndarray:
    """Each row of (N, 3) ``a`` divided by its length (zero rows stay zero)."""
    return a / np.maximum(np.linalg.norm(a, axis=1), 1e-300)[:, None]


def cross3(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~20 us per call in its
    axis handling; this is the same formula without it)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def plane_basis(normal, about_y: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """In-plane basis of a section plane (the paper's eq. (2)).

    Parameters
    ----------
    normal : (3,) array_like
        Unit normal ``n``.
    about_y : bool
        For planes whose normal lies near Z (the feet's sections): ``u =
        normalize(Y x n)`` instead of ``normalize(n x Az)``.

    Returns
    -------
    u, v : (3,) float64 arrays
        ``u = normalize(n x Az)``, the principal axis ``Dp = N x Az``
        (``normalize(n x X)`` when ``n`` is parallel to Az), ``v = n x u``;
        ``(u, v, n)`` is right-handed.
    """
    n = normal
    u = cross3(Y, n) if about_y else cross3(n, Z)
    if u @ u < _PARALLEL:
        u = cross3(n, X)
    u = unit(u)
    return u, cross3(n, u)


def rotate(v, axis, degrees: float) -> np.ndarray:
    """The vector ``v`` rotated about the unit ``axis`` (right-handed).

    Parameters
    ----------
    v, axis : (3,) array_like
    degrees : float
    """
    return Rotation.from_rotvec(np.radians(degrees) * np.asarray(axis, float)).apply(
        np.asarray(v, float))


def rotvec_to_matrix(r) -> np.ndarray:
    """Rotation matrix (3, 3) of a rotation vector (axis times angle, radians)."""
    return Rotation.from_rotvec(np.asarray(r, float)).as_matrix()


def matrix_to_rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of a rotation matrix (inverse of
    :func:`rotvec_to_matrix`)."""
    return Rotation.from_matrix(np.asarray(R, float)).as_rotvec()


def slerp_frame(Fa: np.ndarray, Fb: np.ndarray, t: float) -> np.ndarray:
    """Rotation (3, 3) a fraction ``t`` of the way from frame ``Fa`` to ``Fb``."""
    return Fa @ rotvec_to_matrix(t * matrix_to_rotvec(Fa.T @ Fb))


def slerp_dirs(a, b, ts) -> list[np.ndarray]:
    """Unit directions slerped from ``a`` to ``b`` at each parameter of ``ts``
    (the angle between them computed once)."""
    a, b = unit(a), unit(b)
    c = float(np.clip(a @ b, -1.0, 1.0))
    w = np.arccos(c)
    if w < 1e-8:
        return [unit((1 - t) * a + t * b) for t in ts]
    sw = np.sin(w)
    return [unit((np.sin((1 - t) * w) * a + np.sin(t * w) * b) / sw) for t in ts]


def line_fit(c: np.ndarray):
    """Least-squares line through points (N, 3).

    Returns
    -------
    point : (3,) the points' mean
    direction : (3,) unit
    sse : float
        Sum of squared distances from the line.
    """
    m = c.mean(axis=0)
    u, sv, vt = np.linalg.svd(c - m, full_matrices=False)
    return m, vt[0], float((sv[1:] ** 2).sum())


def closest_between_lines(p1, d1, p2, d2) -> np.ndarray:
    """Midpoint (3,) of the shortest segment between the lines ``p1 + s d1``
    and ``p2 + t d2`` (their mean point when parallel)."""
    w = p1 - p2
    a, b, c = d1 @ d1, d1 @ d2, d2 @ d2
    d, e = d1 @ w, d2 @ w
    den = a * c - b * b
    if abs(den) < 1e-12:
        return 0.5 * (p1 + p2)
    t1 = (b * e - c * d) / den
    t2 = (a * e - b * d) / den
    return 0.5 * ((p1 + t1 * d1) + (p2 + t2 * d2))


def dome_vertex(x: np.ndarray, z: np.ndarray, y: np.ndarray):
    """Vertex of the least-squares paraboloid
    ``y = c0 + c1 x + c2 z + c3 x^2 + c4 z^2 + c5 x z`` through a cap of
    points (a head's crown), or None where it is not a dome (its Hessian not
    negative definite).

    Parameters
    ----------
    x, z, y : (N,) float arrays
        The cap's points, ``x`` and ``z`` about a centre near its top.

    Returns
    -------
    (u, height) or None
        ``u`` the vertex's (x, z), (2,); ``height`` its y.
    """
    A = np.column_stack([np.ones_like(x), x, z, x * x, z * z, x * z])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    H = np.array([[2 * c[3], c[5]], [c[5], 2 * c[4]]])
    if not np.all(np.linalg.eigvalsh(H) < 0):
        return None
    u = np.linalg.solve(H, -c[1:3])
    return u, float(c[0] + c[1] * u[0] + c[2] * u[1] + c[3] * u[0] ** 2 + c[4] * u[1] ** 2
                    + c[5] * u[0] * u[1])
