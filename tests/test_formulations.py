import numpy as np
import pytest
from conftest import random_rotation

from npoint import formulations as F


def test_table2_sizes():
    z = F.get("zhao")
    assert (z.n, z.m, z.sdp_variables) == (12, 7, 78)  # Table 2, "ours"
    ert, eg = F.get("ert"), F.get("eg")
    assert (ert.paper_variables, ert.paper_constraints) == (21, 30)  # §3.3
    assert (ert.n, ert.m) == (22, 31)  # + homogenising y and y² = 1
    assert (eg.paper_variables, eg.paper_constraints) == (15, 16)  # Appendix A
    assert (eg.n, eg.m) == (16, 17)
    assert F.get("11") is z and F.get("(37)") is eg


def _h_zhao(x):
    """Eq. (12a)–(12g) typed out independently of the builder."""
    e1, e2, e3, t = x[0:3], x[3:6], x[6:9], x[9:12]
    return np.array([
        e1 @ e1 - (t[1] ** 2 + t[2] ** 2),
        e2 @ e2 - (t[0] ** 2 + t[2] ** 2),
        e3 @ e3 - (t[0] ** 2 + t[1] ** 2),
        e1 @ e2 + t[0] * t[1],
        e1 @ e3 + t[0] * t[2],
        e2 @ e3 + t[1] * t[2],
        t @ t - 1,
    ])


def test_zhao_matrices_reproduce_eq12(rng):
    form = F.get("zhao")
    for _ in range(20):
        x = rng.normal(size=12)
        np.testing.assert_allclose(form.constraint_values(x), _h_zhao(x), atol=1e-12)
    for A in form.A:
        np.testing.assert_array_equal(A[:9, 9:], 0)  # no cross term between E and t (Thm 2)


@pytest.mark.parametrize("name", ["zhao", "ert", "eg"])
def test_lifted_pose_is_feasible(name, rng):
    form = F.get(name)
    for _ in range(10):
        x = form.lift(random_rotation(rng), rng.normal(size=3))
        assert np.abs(form.constraint_values(x)).max() < 1e-12
        assert np.allclose(form.A, np.transpose(form.A, (0, 2, 1)))


@pytest.mark.parametrize("name", ["zhao", "ert", "eg"])
def test_non_essential_point_is_infeasible(name, rng):
    form = F.get(name)
    x = form.lift(random_rotation(rng), rng.normal(size=3))
    x[:9] += 1e-3 * rng.normal(size=9)
    assert np.abs(form.constraint_values(x)).max() > 1e-5


def test_unknown_formulation():
    with pytest.raises(ValueError, match="unknown formulation 'foo'"):
        F.get("foo")
    with pytest.raises(TypeError):
        F.get(3)
