"""The reference node's kinematics step (flexbeam.system.kernels.kinematics_step): compiled equals
plain Python, rotations compose exactly, and the projection onto the carried directions
recovers the attitude they describe."""
import numpy as np
import pytest
import scipy.spatial.transform as sst

from flexbeam.system import kernels
from flexbeam.timedomain.integrate import matrix_to_quat, quat_to_matrix


def _random_rotation(rng):
    return sst.Rotation.from_rotvec(rng.normal(size=3)).as_matrix()


@pytest.mark.parametrize("nd", [0, 1, 3])
def test_compiled_equals_python_and_projection(rng, nd):
    q0 = matrix_to_quat(_random_rotation(rng))
    pos0, V0, W0, V1, W1 = (rng.normal(size=3) for _ in range(5))
    C_true = _random_rotation(rng)
    axes = np.eye(3) if nd == 3 else (np.array([[0.0, 0.0, -1.0]]) if nd == 1 else np.zeros((0, 3)))
    D = axes @ C_true  # rows: the axes seen in the node frame (C^T axis)
    for w in (0.0, 0.5):
        pos, q = kernels.kinematics_step(q0, pos0, V0, W0, V1, W1, 0.01, w, D, axes, True)
        out = np.empty(7)
        kernels._kinematics_loop(q0, pos0, V0, W0, V1, W1, 0.01, w, D, axes, True, out)  # plain Python
        np.testing.assert_allclose(q, out[:4], atol=1e-14)
        np.testing.assert_allclose(pos, out[4:], atol=1e-14)
        C = quat_to_matrix(q)
        if nd == 3:  # the whole attitude comes from the directions
            np.testing.assert_allclose(C, C_true, atol=1e-12)
        elif nd == 1:  # the tilt does: C^T axis = d
            np.testing.assert_allclose(C.T @ axes[0], D[0], atol=1e-12)


def test_unprojected_rotation_composes(rng):
    """Without projection the attitude is q0 times the rotation by dt (w W0 + (1 - w) W1)."""
    q0 = matrix_to_quat(_random_rotation(rng))
    W0, W1 = rng.normal(size=3), rng.normal(size=3)
    dt, w = 0.3, 0.5
    _, q = kernels.kinematics_step(q0, np.zeros(3), np.zeros(3), W0, np.zeros(3), W1, dt, w, np.zeros((0, 3)),
                                   np.zeros((0, 3)), False)
    expect = quat_to_matrix(q0) @ sst.Rotation.from_rotvec(dt * (w * W0 + (1 - w) * W1)).as_matrix()
    np.testing.assert_allclose(quat_to_matrix(q), expect, atol=1e-13)
