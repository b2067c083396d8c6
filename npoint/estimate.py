"""The result types of :func:`npoint.solve` and their JSON form."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


def write_json(d: dict, path: str | Path | None = None) -> str:
    """``json.dumps`` of a result's ``to_dict()``, also written to ``path`` when given."""
    s = json.dumps(d, indent=2)
    if path is not None:
        Path(path).write_text(s + "\n")
    return s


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
    """A relative pose and how it was obtained.

    ``method="sdp"`` (Algorithm 1) fills the SDP fields; the fast path (``method="fast"``)
    leaves ``sdp_value``, ``dual_value``, the singular values and ``rank_test`` as None unless
    it escalated to the SDP. ``certificate`` holds the fast certificate (:mod:`npoint.fastcert`)
    when one was computed; ``path`` says which route produced the pose: ``"fast"`` (compiled
    kernel, :mod:`npoint.kernels`), ``"fast-batch"`` (the same, from ``solve_many``),
    ``"fast-numpy-certificate"`` (kernel pose, certified by the numpy search with the tiny
    SDP), ``"fast-second-start"``, ``"sdp-escalation"``, ``"uncertified"``, or ``"sdp"``.
    """

    E: np.ndarray
    R: np.ndarray
    t: np.ndarray
    cost: float
    cost_before_polish: float
    sdp_value: float | None
    dual_value: float | None
    singular_values_Xe: np.ndarray | None
    singular_values_Xt: np.ndarray | None
    rank_test: RankTest | None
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
    method: str = "sdp"
    path: str = "sdp"
    certificate: dict | None = None

    @property
    def certified(self) -> bool:
        """True when a (floating-point, error-bounded) certificate proved this pose optimal."""
        return bool(self.certificate and self.certificate.get("certified"))

    @property
    def relative_gap(self) -> float | None:
        """``(cost − sdp_value) / cost``: zero (to solver accuracy) iff the relaxation is tight
        at this pose. Computed from floating-point values: a diagnostic, not a certificate."""
        if self.sdp_value is None:
            return None
        return (self.cost - self.sdp_value) / self.cost if self.cost > 0 else 0.0

    def to_dict(self) -> dict:
        d = asdict(self)
        d["relative_gap"] = self.relative_gap
        return _jsonable(d)

    def to_json(self, path: str | Path | None = None) -> str:
        return write_json(self.to_dict(), path)

    def summary(self) -> str:
        lines = [
            f"N = {self.n_points}, method {self.method} (path: {self.path}), "
            f"formulation {self.formulation}, backend {self.backend}"
            + (f" ({self.sdp_status}, {self.sdp_iterations} it.)" if self.sdp_status else ""),
            "R =\n" + np.array2string(self.R, precision=6, suppress_small=True),
            "t = " + np.array2string(self.t, precision=6, suppress_small=True),
            f"cost (Eq. (7)) = {self.cost:.6e}"
            + (f"   SDP value = {self.sdp_value:.6e}" if self.sdp_value is not None else "")
            + (f"   before polish = {self.cost_before_polish:.6e}" if self.polished else ""),
        ]
        if self.sdp_value is not None:
            lines.append(f"relaxation gap (cost − SDP value)/cost = {self.relative_gap:.2e}")
        rt = self.rank_test
        if rt is not None:
            rt_t = "n/a" if rt.ratio_t is None else f"{rt.ratio_t:.1e}"
            lines.append(f"{rt.name}: {'passed' if rt.passed else 'FAILED'} "
                         f"(σ₂/σ₁ of X_e = {rt.ratio_e:.1e}, X_t = {rt_t}; "
                         f"threshold {rt.threshold:.0e})")
        if self.certificate is not None:
            c = self.certificate
            lines.append(
                f"certificate ({c['formulation']}, {c['method']}): "
                + ("CERTIFIED globally optimal" if c["certified"] else "not certified")
                + f", gap {c['gap_abs']:.2e} ({c['gap_rel']:.1e} relative)")
        lines += [
            f"points in front of both cameras: {self.n_in_front}/{self.n_points}; "
            f"pure rotation: {'yes' if self.pure_rotation else 'no'} "
            f"(statistic {self.pure_rotation_statistic:.3e})",
            f"time: {1e3 * self.timings.get('total', float('nan')):.2f} ms"
            + (f" (SDP {1e3 * self.timings['sdp']:.2f} ms)" if "sdp" in self.timings else ""),
        ]
        return "\n".join(lines)
