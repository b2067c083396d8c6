"""Real pairs (EPFL Strecha, ../shared/data/strecha); skipped when the folder is absent."""

import numpy as np
import pytest
from conftest import STRECHA

import npoint
from npoint import io

pairs = sorted(STRECHA.glob("*.npz")) if STRECHA.is_dir() else []
pytestmark = pytest.mark.skipif(
    not pairs, reason="Strecha data not present (../shared/data/strecha)"
)


@pytest.mark.parametrize("path", pairs[:6], ids=lambda p: p.stem)
def test_ground_truth_inliers_give_accurate_pose(path):
    with np.load(path) as z:
        inl = z["sampson_gt_px"] < 1.0
    d = io.load(path)
    est = npoint.solve(d.f1[inl], d.f2[inl])
    # paper §7.2.2 reports a median of 0.15° / 0.56° on Castle-P19 inliers
    assert npoint.rotation_error_deg(d.R_gt, est.R) < 0.5
    assert npoint.translation_error_deg(d.t_gt, est.t) < 2.0
