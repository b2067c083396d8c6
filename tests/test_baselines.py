"""Each RANSAC adapter returns (R, t) in npoint's convention (pinned on a noise-free scene)."""

import numpy as np
import pytest

import npoint

pytest.importorskip("cv2")
pytest.importorskip("poselib")
from npoint.baselines import METHODS, estimate  # noqa: E402


@pytest.mark.parametrize("method", METHODS)
def test_adapter_convention_noise_free(method):
    sc = npoint.make_scene(80, 0.0, seed=11, fov_deg=90.0)
    r = estimate(sc.f1, sc.f2, method=method)
    assert npoint.rotation_error_deg(sc.R, r.R) < 1e-3
    assert npoint.translation_error_deg(sc.t, r.t) < 1e-2
    assert r.inliers.all() and r.n_used == 80


@pytest.mark.parametrize("method", METHODS)
def test_adapter_pixels_with_K(method):
    sc = npoint.make_scene(80, 0.0, seed=12, fov_deg=90.0)
    K = np.array([[700.0, 0, 320], [0, 700, 240], [0, 0, 1]])
    x1 = (sc.f1 / sc.f1[:, 2:]) @ K.T
    x2 = (sc.f2 / sc.f2[:, 2:]) @ K.T
    r = estimate(method=method, pixels1=x1[:, :2], pixels2=x2[:, :2], K=K)
    assert npoint.rotation_error_deg(sc.R, r.R) < 1e-3


def test_adapter_errors():
    sc = npoint.make_scene(20, 0.0, seed=1, fov_deg=90.0)
    with pytest.raises(ValueError, match="unknown baseline"):
        estimate(sc.f1, sc.f2, method="ransac-6pt")
    f1 = sc.f1.copy()
    f1[:, 2] = -np.abs(f1[:, 2])
    with pytest.raises(ValueError, match="in front of both cameras"):
        estimate(f1, sc.f2)
