"""Projection, reprojection with depth, and the virtual cameras."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracker.body import CameraIntrinsics
from tracker.thesis.projection import (
    CameraSampler,
    look_at,
    project,
    project_many,
    projection_matrix,
    reproject,
)

K = CameraIntrinsics().matrix


def test_project_then_reproject_gives_the_point_back():
    rng = np.random.default_rng(0)
    R = Rotation.random(random_state=1).as_matrix()
    t = np.array([0.2, -0.1, 3.0])
    P = projection_matrix(K, R, t)
    points = rng.uniform(-0.8, 0.8, (50, 3))
    pixels, depth = project(points, P)
    assert np.all(depth > 0)
    assert np.allclose(reproject(pixels, depth, P), points, atol=1e-9)


def test_reprojection_is_the_thesis_formula():
    R = Rotation.from_euler("xyz", [5, -10, 3], degrees=True).as_matrix()
    t = np.array([0.1, 0.3, 2.5])
    P = projection_matrix(K, R, t)
    u, v, z = 400.0, 200.0, 2.7
    # X = P[:, :3]^-1 ([u z, v z, z] - P[:, 3])
    expected = np.linalg.inv(P[:, :3]) @ (np.array([u * z, v * z, z]) - P[:, 3])
    assert np.allclose(reproject(np.array([u, v]), np.array(z), P), expected)


def test_project_many_matches_project_per_camera():
    rng = np.random.default_rng(2)
    R = Rotation.random(3, random_state=3).as_matrix()
    t = rng.uniform(-0.2, 0.2, (3, 3)) + [0, 0, 3]
    points = rng.uniform(-0.5, 0.5, (3, 7, 3))
    pixels, depth = project_many(points, K, R, t)
    for i in range(3):
        one_pixels, one_depth = project(points[i], projection_matrix(K, R[i], t[i]))
        assert np.allclose(pixels[i], one_pixels)
        assert np.allclose(depth[i], one_depth)


def test_look_at_puts_the_target_at_the_principal_point_level():
    R, t = look_at(np.array([1.0, 1.5, 3.0]), np.array([0.0, 0.2, 0.0]))
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1)
    pixels, depth = project(np.array([0.0, 0.2, 0.0]), projection_matrix(K, R, t))
    assert np.allclose(pixels, K[:2, 2]) and depth > 0
    assert R[0, 1] == pytest.approx(0.0)  # the camera's x axis stays horizontal


def test_sampled_cameras_see_the_person_from_the_front_within_range():
    sampler = CameraSampler()
    rng = np.random.default_rng(4)
    targets = np.zeros((500, 3))
    R, t = sampler.sample(targets, rng)
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    centres = -np.einsum("nji,nj->ni", R, t)  # camera positions, C = -R' t
    distance = np.linalg.norm(centres[:, [0, 2]], axis=1)
    assert distance.min() >= 1.5 - 1e-9 and distance.max() <= 4.0 + 1e-9
    assert np.all(centres[:, 2] > 0)  # in front of a person facing +z
    pixels, depth = project_many(targets[:, None], K, R, t)
    assert np.all(depth > 0)
    assert np.all(np.abs(pixels[:, 0, 0] - K[0, 2]) < 320)  # the person is in the picture
