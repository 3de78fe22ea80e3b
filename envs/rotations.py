"""The rotation arithmetic of the arms' control step, on scipy's own compiled kernels.

scipy (>= 1.15) answers a ``Rotation`` call on NumPy input by promoting and dispatching the
arrays in Python, then calling its Cython module ``_rotation_cy``; for one rotation the dispatch
is most of the 0.1 ms a call costs. The IK computes one rotation error per iteration and the
end-effector controller composes one rotation per step, so these functions call the kernels
themselves: the arithmetic is scipy's to the bit, so every episode stays as it was
(``tests/test_envs.py`` checks them against the public API). Where the kernels are not there
(another scipy), they are the public API.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

try:
    from scipy.spatial.transform import _rotation_cy as _cy

    _KERNELS = all(
        hasattr(_cy, f)
        for f in (
            "_from_matrix_orthogonal",
            "as_rotvec",
            "as_matrix",
            "from_euler",
            "compose_quat",
            "from_quat",
        )
    )
except ImportError:
    _cy, _KERNELS = None, False

# scipy's orthogonality test of ``from_matrix`` is ``isclose(M @ M.T, I, atol=1e-12)`` (rtol 1e-5):
# |G - I| <= 1e-12 + 1e-5 on the diagonal and 1e-12 off it.
_DIAG_TOL, _OFF_TOL = 1e-12 + 1e-5, 1e-12


def rotvec_of_matrix(matrix: np.ndarray) -> np.ndarray:
    """``Rotation.from_matrix(matrix).as_rotvec()`` for one 3x3 rotation matrix.

    scipy re-orthogonalises (by SVD) a matrix that fails its orthogonality test and refuses one
    whose determinant is not positive; such a matrix goes through the public API, so its result
    (or error) is scipy's too. The rest are what the IK sees: products of two rotation matrices,
    orthogonal to rounding, for which scipy computes ``_from_matrix_orthogonal`` directly."""
    m = np.asarray(matrix, dtype=np.float64).reshape(1, 3, 3)
    if not _KERNELS or not _orthogonal_and_right_handed(m):
        return Rotation.from_matrix(matrix).as_rotvec()
    return _cy.as_rotvec(_cy._from_matrix_orthogonal(m), False)[0]


def _orthogonal_and_right_handed(m: np.ndarray) -> bool:
    """scipy's two tests of ``from_matrix`` on one (1, 3, 3) matrix, on Python floats (the numpy
    calls cost more than the kernels): the Gram matrix within its tolerance of the identity, and a
    positive determinant (for a matrix that passed the first, the sign of the triple product). A
    matrix with a NaN fails, so scipy decides what it gives."""
    g = (m @ np.transpose(m, (0, 2, 1))).ravel().tolist()
    if not all(abs(g[i] - 1.0) <= _DIAG_TOL for i in (0, 4, 8)):  # written so NaN fails
        return False
    if not all(abs(g[i]) <= _OFF_TOL for i in (1, 2, 3, 5, 6, 7)):
        return False
    (a, b, c), (d, e, f), (p, q, r) = m[0].tolist()
    return a * (e * r - f * q) - b * (d * r - f * p) + c * (d * q - e * p) > 0.0


def compose_euler(angles: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """The quaternion (scalar last) of ``Rotation.from_euler("xyz", angles) * R`` where ``R`` is
    the rotation whose stored quaternion is ``quat``."""
    a = np.asarray(angles, dtype=np.float64).reshape(1, 3)
    q = np.asarray(quat, dtype=np.float64).reshape(1, 4)
    if not _KERNELS:
        return (Rotation.from_euler("xyz", a[0]) * rotation(q[0])).as_quat()
    composed = _cy.compose_quat(_cy.from_euler("xyz", a, False), q)
    return _cy.from_quat(composed, normalize=True, copy=False, scalar_first=False)[0]


def quat_matrix(quat: np.ndarray) -> np.ndarray:
    """``R.as_matrix()`` of the rotation whose stored quaternion is ``quat``."""
    if not _KERNELS:
        return rotation(quat).as_matrix()
    return _cy.as_matrix(np.asarray(quat, dtype=np.float64).reshape(1, 4))[0]


def rotation(quat: np.ndarray) -> Rotation:
    """The ``Rotation`` that stores ``quat`` as it is (no renormalisation, which could move its
    last bit)."""
    return Rotation(np.asarray(quat, dtype=np.float64), normalize=False)
