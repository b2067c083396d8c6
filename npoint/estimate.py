"""The result types of :func:`npoint.solve` and their JSON form."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


@dataclass(frozen=True)
class RankTest:
    """The rank diagnostic of Theorem 2: rank(X_e) = rank(X_t) = 1.

    It is a *diagnostic* computed from a floating-point SDP solution (σ₂/σ₁ of each block
    below ``threshold``), not a proof of optimality: rigorous certificates are ``verify``'s job.
    For a formulation without a t block (Eq. (37)) only X_e is tested.
    """

    passed: bool
    threshold: float
    ratio_e: float
    ratio_t: float | None
    name: str = "Theorem 2 rank diagnostic (not a proof)"


@dataclass
class Estimate:
    """A relative pose and how it was obtained (Algorithm 1)."""

    E: np.ndarray
    R: np.ndarray
    t: np.ndarray
    cost: float
    cost_before_polish: float
    sdp_value: float
    dual_value: float
    singular_values_Xe: np.ndarray
    singular_values_Xt: np.ndarray | None
    rank_test: RankTest
    pure_rotation: bool
    pure_rotation_statistic: float
    n_points: int
    n_in_front: int
    backend: str
    formulation: str
    polished: bool
    sdp_status: str
    sdp_iterations: int
    timings: dict = field(default_factory=dict)
    local_iterations: int = 0

    @property
    def relative_gap(self) -> float:
        """``(cost − sdp_value) / cost``: zero (to solver accuracy) iff the relaxation is tight
        at this pose. Computed from floating-point values: a diagnostic, not a certificate."""
        return (self.cost - self.sdp_value) / self.cost if self.cost > 0 else 0.0

    def to_dict(self) -> dict:
        d = asdict(self)
        d["relative_gap"] = self.relative_gap
        return _jsonable(d)

    def to_json(self, path: str | Path | None = None, **kw) -> str:
        s = json.dumps(self.to_dict(), indent=2, **kw)
        if path is not None:
            Path(path).write_text(s + "\n")
        return s

    def summary(self) -> str:
        rt = self.rank_test
        rt_t = "n/a" if rt.ratio_t is None else f"{rt.ratio_t:.1e}"
        lines = [
            f"N = {self.n_points}, formulation {self.formulation}, backend {self.backend} "
            f"({self.sdp_status}, {self.sdp_iterations} iterations)",
            "R =\n" + np.array2string(self.R, precision=6, suppress_small=True),
            "t = " + np.array2string(self.t, precision=6, suppress_small=True),
            f"cost (Eq. (7)) = {self.cost:.6e}   SDP value = {self.sdp_value:.6e}"
            + (f"   before polish = {self.cost_before_polish:.6e}" if self.polished else ""),
            f"relaxation gap (cost − SDP value)/cost = {self.relative_gap:.2e}",
            f"{rt.name}: {'passed' if rt.passed else 'FAILED'} "
            f"(σ₂/σ₁ of X_e = {rt.ratio_e:.1e}, X_t = {rt_t}; threshold {rt.threshold:.0e})",
            f"points in front of both cameras: {self.n_in_front}/{self.n_points}; "
            f"pure rotation: {'yes' if self.pure_rotation else 'no'} "
            f"(statistic {self.pure_rotation_statistic:.3e})",
            f"time: {1e3 * self.timings.get('total', float('nan')):.2f} ms "
            f"(SDP {1e3 * self.timings.get('sdp', float('nan')):.2f} ms)",
        ]
        return "\n".join(lines)
