"""Small vectorised helpers for cross products, skew matrices and rotations.

All functions broadcast over leading axes and accept complex input (the Jacobian tests use
complex-step differentiation through the residual).
"""
from __future__ import annotations

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix v~ with v~ @ w = v x w; shape (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v)
    out = np.zeros(v.shape[:-1] + (3, 3), dtype=v.dtype)
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (faster than np.cross for small arrays, complex-safe)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    c0 = a1 * b2 - a2 * b1
    out = np.empty(c0.shape + (3,), dtype=c0.dtype)
    out[..., 0] = c0
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def rotvec_exp(k: np.ndarray, length: float | np.ndarray) -> np.ndarray:
    """Rotation expm(k~ * length) for curvature vector(s) k (..., 3) (Rodrigues)."""
    k = np.asarray(k, dtype=float)
    phi = k * np.asarray(length, dtype=float)[..., None]
    th = np.linalg.norm(phi, axis=-1)
    kt = skew(phi)
    kt2 = kt @ kt
    small = th < 1e-8
    ths = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th ** 2 / 6.0, np.sin(ths) / ths)
    b = np.where(small, 0.5 - th ** 2 / 24.0, (1.0 - np.cos(ths)) / ths ** 2)
    eye = np.broadcast_to(np.eye(3), kt.shape)
    return eye + a[..., None, None] * kt + b[..., None, None] * kt2


def rotvec_exp_integral(k: np.ndarray, length: float | np.ndarray) -> np.ndarray:
    """Integral of expm(k~ s) ds from 0 to length, (..., 3, 3).

    Used to integrate r' = C (e1 + gamma) exactly over an element of constant curvature.
    """
    k = np.asarray(k, dtype=float)
    length = np.asarray(length, dtype=float)
    kn = np.linalg.norm(k, axis=-1)
    kt = skew(k)
    kt2 = kt @ kt
    th = kn * length
    small = th < 1e-6
    kns = np.where(small, 1.0, kn)
    # l I + (1 - cos(kl))/k^2 K + (kl - sin(kl))/k^3 K^2, with series for small kl
    a = np.where(small, length ** 2 / 2.0 - length ** 4 * kn ** 2 / 24.0, (1.0 - np.cos(th)) / kns ** 2)
    b = np.where(small, length ** 3 / 6.0 - length ** 5 * kn ** 2 / 120.0,
                 (th - np.sin(th)) / kns ** 3)
    eye = np.broadcast_to(np.eye(3), kt.shape)
    return length[..., None, None] * eye + a[..., None, None] * kt + b[..., None, None] * kt2


def frame_from(tangent: np.ndarray, normal_hint: np.ndarray, twist: float = 0.0) -> np.ndarray:
    """Rotation matrix C^{iB} = [b1 b2 b3] (columns) from b1 and a b3 hint, then twisted about b1.

    b2 = hint x b1 (normalised), b3 = b1 x b2, so b3 is the hint made normal to b1.
    """
    b1 = np.asarray(tangent, dtype=float)
    b1 = b1 / np.linalg.norm(b1)
    b2 = cross(np.asarray(normal_hint, dtype=float), b1)
    b2 /= np.linalg.norm(b2)
    b3 = cross(b1, b2)
    c, s = np.cos(twist), np.sin(twist)
    return np.column_stack([b1, c * b2 + s * b3, -s * b2 + c * b3])


def quat_matrix(q):
    """Rotation matrix of the quaternion q = [w, x, y, z] (normalised first)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    n = w * w + x * x + y * y + z * z
    w, x, y, z = w / np.sqrt(n), x / np.sqrt(n), y / np.sqrt(n), z / np.sqrt(n)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_quat(C):
    """Unit quaternion [w, x, y, z] of a rotation matrix (Shepperd's method)."""
    q = np.zeros(4)
    tr = C[0, 0] + C[1, 1] + C[2, 2]
    if tr > 0:
        s = 2 * np.sqrt(1 + tr)
        q[0], q[1], q[2], q[3] = 0.25 * s, (C[2, 1] - C[1, 2]) / s, (C[0, 2] - C[2, 0]) / s, (C[1, 0] - C[0, 1]) / s
    else:
        i = 0
        if C[1, 1] > C[i, i]:
            i = 1
        if C[2, 2] > C[i, i]:
            i = 2
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * np.sqrt(1 + C[i, i] - C[j, j] - C[k, k])
        q[0] = (C[k, j] - C[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (C[j, i] + C[i, j]) / s
        q[1 + k] = (C[k, i] + C[i, k]) / s
    return q / np.sqrt(q @ q)
