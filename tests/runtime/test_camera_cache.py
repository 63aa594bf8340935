"""CameraModel's cached nominal-pose matrices give what the methods computed before, and stay unharmed."""

from __future__ import annotations

import numpy as np
import pytest

from runtime.camera import CameraModel, nominal_geometry


@pytest.mark.parametrize("cam", [CameraModel(), CameraModel().scaled(640, 480).with_pose(height_m=1.3, pitch_deg=35.0)])
def test_cached_matrices_equal_the_direct_computation(cam) -> None:
    direct_axes = cam._camera_axes(None, 0.0)
    direct_h = cam._floor_to_pixel(None, 0.0, None)
    np.testing.assert_allclose(cam.camera_axes(), direct_axes)
    np.testing.assert_allclose(cam.floor_to_pixel(), direct_h)
    np.testing.assert_allclose(cam.pixel_to_floor(), np.linalg.inv(direct_h))
    np.testing.assert_allclose(cam.camera_axes(0.2, 0.1), cam._camera_axes(0.2, 0.1))  # a non-nominal pose
    rng = np.random.default_rng(3)
    u, v = rng.uniform(0, cam.width, 50), rng.uniform(cam.height / 2, cam.height, 50)
    r, f, hit = cam.unproject(u, v)
    assert hit.all()
    pu, pv, front = cam.project(r, f)
    np.testing.assert_allclose(pu, u, atol=1e-6)
    np.testing.assert_allclose(pv, v, atol=1e-6)
    assert front.all()


def test_returned_matrices_are_copies_and_the_cache_is_read_only() -> None:
    cam = CameraModel()
    h = cam.floor_to_pixel()
    h[:] = 0.0  # a caller may scribble on its copy
    assert np.abs(cam.floor_to_pixel()).sum() > 0
    geo = nominal_geometry(cam)
    with pytest.raises(ValueError):
        geo.pixel_to_floor[0, 0] = 1.0
    assert nominal_geometry(CameraModel()) is geo  # equal models share one entry
