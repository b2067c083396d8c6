"""npoint: certifiably globally optimal relative pose (J. Zhao, TPAMI 2020).

``import npoint`` loads numpy and scipy only; SDP solvers are imported when first used.
"""

from .batch import solve_many
from .estimate import Estimate, RankTest
from .geometry import bearings, essential, rotation_error_deg, translation_error_deg
from .problem import Problem, data_matrix, residuals
from .robust import RobustEstimate, solve_robust
from .solver import SolverError, solve
from .synthetic import Scene, make_scene

__version__ = "0.1.0"

__all__ = [
    "Estimate",
    "Problem",
    "RankTest",
    "RobustEstimate",
    "Scene",
    "SolverError",
    "bearings",
    "data_matrix",
    "essential",
    "make_scene",
    "residuals",
    "rotation_error_deg",
    "solve",
    "solve_many",
    "solve_robust",
    "translation_error_deg",
]
