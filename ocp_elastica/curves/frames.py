"""Frames along space curves: a vector perpendicular to a tangent, and parallel (twist-free) normals."""

from __future__ import annotations

import numpy as np


def perpendicular(t: np.ndarray) -> np.ndarray:
    """t × e_i with e_i the coordinate axis least aligned with ``t``: perpendicular to t, not normalised."""
    return np.cross(t, np.eye(3)[int(np.argmin(np.abs(t)))])


def perpendicular_pair(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing the unit vector ``t`` to a right-handed orthonormal basis."""
    n1 = perpendicular(t)
    n1 /= np.linalg.norm(n1)
    return n1, np.cross(t, n1)


def parallel_frame(position: np.ndarray, tangent: np.ndarray, u0: np.ndarray | None = None) -> np.ndarray:
    """Parallel (rotation-minimising) unit normals U along a sampled curve in R³ (U' = −⟨U, T'⟩T), from ``u0``
    made orthogonal to T[0] (default: e_z for a curve in the xy plane, else the axis least aligned with T[0]):
    the double reflection method (Wang, Jüttler, Zheng, Liu 2008), fourth-order accurate in the sample
    spacing. ``tangent``: unit tangents (n × 3) at the samples ``position`` (n × 3)."""
    if u0 is None:
        t0 = tangent[0]
        u0 = np.eye(3)[2] if abs(t0[2]) < 0.5 else np.eye(3)[int(np.argmin(np.abs(t0)))]
    u = np.zeros_like(tangent)
    u[0] = u0 - np.dot(u0, tangent[0]) * tangent[0]
    u[0] /= np.linalg.norm(u[0])
    for i in range(len(tangent) - 1):
        v1 = position[i + 1] - position[i]
        c1 = np.dot(v1, v1)
        if c1 < 1e-300:
            u[i + 1] = u[i]
            continue
        r = u[i] - (2 / c1) * np.dot(v1, u[i]) * v1
        tl = tangent[i] - (2 / c1) * np.dot(v1, tangent[i]) * v1
        v2 = tangent[i + 1] - tl
        c2 = np.dot(v2, v2)
        u[i + 1] = r - (2 / c2) * np.dot(v2, r) * v2 if c2 > 1e-300 else r
    return u
