"""The result types of :func:`npoint.solve` and their JSON form."""

from __future__ import annotations

import importlib
import json
import sys
from dataclasses import asdict, dataclass, field
from enum import Enum
from os import PathLike
from pathlib import Path

import numpy as np

from .status import Route


def write_json(d: dict, path: str | PathLike | None = None) -> str:
    """``json.dumps`` of a result's ``to_dict()``, also written to ``path`` when given.

    Parameters
    ----------
    d : dict
        A JSON-serialisable dictionary (a result's ``to_dict()``).
    path : str or PathLike, optional
        File to write (with a trailing newline).

    Returns
    -------
    str
        The JSON text (indented by 2).
    """
    s = json.dumps(d, indent=2)
    if path is not None:
        Path(path).write_text(s + "\n")
    return s


def read_json(path: str | PathLike) -> dict:
    """A result file written by ``to_json``, or a clear error.

    Parameters
    ----------
    path : str or PathLike
        The file.

    Returns
    -------
    dict
        The JSON object.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Not JSON, or not a JSON object.
    """
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{p}: no such file") from None
    except (json.JSONDecodeError, RecursionError, UnicodeDecodeError) as exc:
        raise ValueError(f"{p}: not a JSON result file ({type(exc).__name__})") from None
    if not isinstance(d, dict):
        raise ValueError(f"{p}: expected a JSON object")
    return d


def _jsonable(v):
    if isinstance(v, Enum):
        return v.value
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


MIN_IN_FRONT = 0.95
""":attr:`Estimate.warnings` flags a pose with less than this fraction of the points in front
of both cameras (``npoint solve``, ``solve-many`` and ``certify`` exit 3 then)."""


@dataclass(frozen=True)
class RankTest:
    """The rank diagnostic of Theorem 2: rank(X_e) = rank(X_t) = 1.

    It is a *diagnostic* computed from a floating-point SDP solution (σ₂/σ₁ of each block
    below ``threshold``), not a proof of optimality: rigorous certificates are ``verify``'s job.
    For a formulation without a t block (Eq. (37)) only X_e is tested.

    Attributes
    ----------
    passed : bool
        Both ratios are below ``threshold``.
    threshold : float
        The threshold on σ₂/σ₁ (:data:`npoint.solver.RANK_THRESHOLD` by default).
    ratio_e : float
        σ₂/σ₁ of the X_e block (the 9×9 block of e = vec(E)).
    ratio_t : float or None
        σ₂/σ₁ of the X_t block, None without a t block.
    name : str
        How reports label it.

    References
    ----------
    J. Zhao, TPAMI 2020, Theorem 2 and §7.3 (which tests σ₂ of X_e*). npoint's theory suite
    refutes the theorem's "only if" (docs/theory-report.md): the test can pass where the
    relaxation is not tight.
    """

    passed: bool
    threshold: float
    ratio_e: float
    ratio_t: float | None
    name: str = "Theorem 2 rank diagnostic (not a proof)"


_CORE = __package__ + ".core"

FAST_FIELDS = ("E", "R", "t", "cost", "n_points", "n_in_front", "pure_rotation",
               "pure_rotation_statistic", "cost_before_polish", "path", "local_iterations",
               "certificate", "timings")
"""The fields of :class:`Estimate` that the core's single-problem binding sets, in the order it
fills them (``Engine.estimate1`` in src/bindings.cpp builds the estimate of
:func:`npoint.solve`'s fast route there); the other fields keep their defaults."""


class PendingCertificate(tuple):
    """The verdict and multipliers of one problem as the core returned them, turned into the
    certificate dict (:func:`npoint.core.certificate_from`) when ``Estimate.certificate`` is
    first read.

    The proof is complete when the core returns (the verdict is computed there); only its
    Python rendering is deferred, so that a caller who reads ``est.certified``, ``est.R`` and
    ``est.t`` does not pay for a 21-entry dict per solve (docs/notes/speed.md).

    A triple ``(certified, s, lam)`` (a tuple: made without a Python-level ``__init__``, and
    ``Estimate.certified`` reads item 0 without a call):

    certified : bool
        The verdict, ``s[npoint.core.COL["certified"]] > 0`` (:meth:`of`).
    s : tuple of float
        The scalars :data:`npoint.core.SCALARS` (those of :func:`npoint.core.run_one`).
    lam : (23,) ndarray
        The multipliers in the units of Eq. (7).
    """

    __slots__ = ()

    @classmethod
    def of(cls, s: tuple[float, ...], lam: np.ndarray) -> PendingCertificate:
        """The pending certificate of the core's output for one problem.

        Parameters
        ----------
        s : tuple of float
            The scalars :data:`npoint.core.SCALARS` (those of :func:`npoint.core.run_one`).
        lam : (23,) ndarray
            The multipliers (those of :func:`npoint.core.run_one`).

        Returns
        -------
        PendingCertificate
        """
        from .core import COL

        return cls((s[COL["certified"]] > 0, s, lam))

    def build(self) -> dict:
        """The certificate dict (:func:`npoint.core.certificate_from`)."""
        # npoint.core made this object, so it is loaded: a dict lookup, not an import statement
        # (whose machinery cost ~8 µs of the first read right after a solve)
        core = sys.modules.get(_CORE) or importlib.import_module(_CORE)
        return core.certificate_from(self[1], self[2].tolist())


class _CertificateField:
    """The ``certificate`` field of :class:`Estimate`: a dict (or None), or a
    :class:`PendingCertificate` that becomes its dict on first read and stays that dict. A data
    descriptor storing the value under the instance's own ``certificate`` key, as a plain field
    would (so pickles of either version load in the other; :meth:`Estimate.__getstate__`
    pickles the dict); dataclasses call ``__get__`` with no instance for the default, None."""

    def __get__(self, obj, objtype=None):
        if obj is None:
            return None
        v = obj.__dict__.get("certificate")
        if type(v) is PendingCertificate:
            v = obj.__dict__["certificate"] = v.build()
        return v

    def __set__(self, obj, value):
        obj.__dict__["certificate"] = value


@dataclass
class Estimate:
    """A relative pose and how it was obtained (the result of :func:`npoint.solve`).

    ``path`` says which route produced the pose: ``"fast"`` (the compiled core:
    :mod:`npoint.core`), ``"fast-batch"`` (the same, from ``solve_many``),
    ``"fast-second-start"`` (a second local start), ``"sdp-escalation"`` (the SDP of the
    formulation, polished and certified by the core), ``"uncertified"`` (the best pose found,
    no certificate closed) or ``"sdp"`` (Algorithm 1). ``certificate`` is the core's rigorous
    certificate (docs/notes/rigour.md) when one was computed; the SDP fields
    (``sdp_value`` … ``rank_test``) are filled only where an SDP was solved, and are
    floating-point diagnostics of the solver, not proofs (``sdp_quality`` says how the
    solver finished: ``optimal``, ``inaccurate``).

    Attributes
    ----------
    E : (3, 3) ndarray
        ``[t]× R`` (Eq. (1)), ``‖E‖_F² = 2``.
    R : (3, 3) ndarray
        Rotation mapping view-2 vectors into view 1.
    t : (3,) ndarray
        Unit translation: the centre of camera 2 in the frame of camera 1.
    cost : float
        The algebraic error of Eq. (7) (weighted: Eq. (13)) at the pose.
    n_points, n_in_front : int
        Correspondences, and those in front of both cameras at the pose (cheirality).
    pure_rotation : bool
        The pure-rotation statistic is below the threshold (§4.1).
    pure_rotation_statistic : float
        Mean sine of the parallax angle (:func:`npoint.geometry.pure_rotation_statistic`).
    cost_before_polish : float
        The cost at the start (8-point pose, or the rounded SDP solution); on the fast path
        Newton's value, accurate to ~1e-16·tr C absolute (``cost`` is from the residuals).
    method : str
        ``"fast"`` or ``"sdp"``.
    path : Route
        The route that produced the pose.
    formulation, backend : str
        The relaxation and the SDP solver, where one was solved.
    polished : bool
        Whether the local refinement ran.
    local_iterations : int
        Newton iterations.
    certificate : dict or None
        The core's certificate: ``certified``, ``reason``, ``lower_bound``, ``upper_bound``,
        ``gap_abs``, ``gap_rel``, ``tol_rel``, ``tol_abs``, the multipliers ``lam`` and shift
        ``delta`` (:func:`npoint.core.certificate_from`). The fast path proves the verdict in
        the core; the dict is built on its first read (:attr:`certified` does not need it).
    sdp_value, dual_value : float or None
        Primal and dual objective of the SDP (18)/(19), floating point.
    singular_values_Xe, singular_values_Xt : ndarray or None
        Singular values of the SDP solution's blocks.
    rank_test : RankTest or None
        The Theorem 2 diagnostic.
    sdp_status, sdp_quality : str
        The solver's status and its mapping (:class:`npoint.SDPQuality`).
    sdp_iterations : int
        Interior-point iterations.
    timings : dict
        Seconds per stage (``total`` always).

    References
    ----------
    J. Zhao, TPAMI 2020: Eq. (1), (7), (13), (18)–(20), Theorem 2, §4.1.
    """

    E: np.ndarray
    R: np.ndarray
    t: np.ndarray
    cost: float
    n_points: int
    n_in_front: int
    pure_rotation: bool
    pure_rotation_statistic: float
    cost_before_polish: float = float("nan")
    method: str = "fast"
    path: Route = Route.FAST
    formulation: str = "adjugate"
    backend: str = "none"
    polished: bool = True
    local_iterations: int = 0
    certificate: dict | None = _CertificateField()
    sdp_value: float | None = None
    dual_value: float | None = None
    singular_values_Xe: np.ndarray | None = None
    singular_values_Xt: np.ndarray | None = None
    rank_test: RankTest | None = None
    sdp_status: str = ""
    sdp_quality: str = ""
    sdp_iterations: int = 0
    timings: dict = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        """True when the core's rigorous certificate proved this pose optimal within its
        stated tolerance (``certificate["tol_rel"]``, ``certificate["tol_abs"]``)."""
        c = self.__dict__.get("certificate")
        if type(c) is PendingCertificate:
            return c[0]  # its verdict, without building the dict
        return bool(c and c.get("certified"))

    @classmethod
    def _of_fields(cls, fields: dict) -> Estimate:
        """An estimate holding ``fields`` (field names → values; ``timings`` among them), its
        other fields at their defaults (read from the class), made without running
        ``__init__``: the fast path's constructor (assigning all 26 fields cost ~2 µs of a
        solve with cold caches, docs/notes/speed.md). tests/test_fast.py checks the names."""
        obj = object.__new__(cls)
        obj.__dict__.update(fields)
        return obj

    def __getstate__(self) -> dict:
        # pickles carry the certificate's dict (readable without PendingCertificate)
        state = dict(self.__dict__)
        state["certificate"] = self.certificate
        return state

    @property
    def warnings(self) -> list[str]:
        """What makes the pose suspicious although it may be certified: fewer than
        :data:`MIN_IN_FRONT` of the points in front of both cameras (for the least-squares
        problem of all matches this usually means outliers; use :func:`npoint.solve_robust`)."""
        frac = self.n_in_front / max(self.n_points, 1)
        if frac < MIN_IN_FRONT:
            return [f"only {100 * frac:.1f} % of the points lie in front of both cameras: the "
                    "data may contain outliers (try `npoint robust`) or the pose is wrong"]
        return []

    @property
    def relative_gap(self) -> float | None:
        """``(cost − sdp_value) / cost`` where an SDP was solved: a diagnostic computed from
        floating-point solver output, not a certificate."""
        if self.sdp_value is None:
            return None
        return (self.cost - self.sdp_value) / self.cost if self.cost > 0 else 0.0

    def to_dict(self) -> dict:
        """A JSON-ready dictionary of every field, with ``certified`` and ``relative_gap``.

        Returns
        -------
        dict
            Arrays as lists, enums as their strings; :meth:`from_dict` inverts it.
        """
        d = asdict(self)
        d["relative_gap"] = self.relative_gap
        d["certified"] = self.certified
        return _jsonable(d)

    def to_json(self, path: str | PathLike | None = None) -> str:
        """The estimate as JSON text, also written to ``path`` when given.

        Parameters
        ----------
        path : str or PathLike, optional
            File to write.

        Returns
        -------
        str
        """
        return write_json(self.to_dict(), path)

    @classmethod
    def from_dict(cls, d: dict) -> Estimate:
        """The inverse of :meth:`to_dict` (arrays become numpy arrays again).

        Parameters
        ----------
        d : dict
            A dictionary written by :meth:`to_dict`.

        Returns
        -------
        Estimate
        """
        kw = {k: d[k] for k in cls.__dataclass_fields__ if k in d}
        for k in ("E", "R", "t", "singular_values_Xe", "singular_values_Xt"):
            if kw.get(k) is not None:
                kw[k] = np.asarray(kw[k], dtype=float)
        if kw.get("rank_test") is not None:
            kw["rank_test"] = RankTest(**kw["rank_test"])
        kw["path"] = Route(kw.get("path", "fast"))
        return cls(**kw)

    @classmethod
    def from_json(cls, path: str | PathLike) -> Estimate:
        """Read an estimate written by :meth:`to_json`.

        Parameters
        ----------
        path : str or PathLike
            The file.

        Returns
        -------
        Estimate

        Raises
        ------
        FileNotFoundError, ValueError
            Missing or unreadable file.
        """
        return cls.from_dict(read_json(path))

    def summary(self) -> str:
        """A human-readable multi-line summary (what ``npoint solve`` prints).

        Returns
        -------
        str
            Route, pose, cost, SDP diagnostics where an SDP was solved, the certificate's verdict,
            cheirality, pure-rotation statistic and time.
        """
        head = f"N = {self.n_points}, method {self.method} (path: {self.path})"
        if self.backend != "none":
            head += (f", formulation {self.formulation}, backend {self.backend}"
                     f" ({self.sdp_status}, {self.sdp_iterations} it.)")
        lines = [
            head,
            "R =\n" + np.array2string(self.R, precision=6, suppress_small=True),
            "t = " + np.array2string(self.t, precision=6, suppress_small=True),
            f"cost (Eq. (7)) = {self.cost:.6e}"
            + (f"   SDP value = {self.sdp_value:.6e}" if self.sdp_value is not None else "")
            + (f"   before polish = {self.cost_before_polish:.6e}" if self.polished
               and np.isfinite(self.cost_before_polish) else ""),
        ]
        if self.sdp_value is not None:
            lines.append(f"relaxation gap (cost − SDP value)/cost = {self.relative_gap:.2e} "
                         f"(solver's floating-point values, {self.sdp_quality}; not a proof)")
        rt = self.rank_test
        if rt is not None:
            rt_t = "n/a" if rt.ratio_t is None else f"{rt.ratio_t:.1e}"
            lines.append(f"{rt.name}: {'passed' if rt.passed else 'FAILED'} "
                         f"(σ₂/σ₁ of X_e = {rt.ratio_e:.1e}, X_t = {rt_t}; "
                         f"threshold {rt.threshold:.0e})")
        if self.certificate is not None:
            lines.append(certificate_line(self.certificate))
        lines += [
            f"points in front of both cameras: {self.n_in_front}/{self.n_points}; "
            f"pure rotation: {'yes' if self.pure_rotation else 'no'} "
            f"(statistic {self.pure_rotation_statistic:.3e})",
            f"time: {1e3 * self.timings.get('total', float('nan')):.3f} ms"
            + (f" (SDP {1e3 * self.timings['sdp']:.2f} ms)" if "sdp" in self.timings else ""),
        ]
        return "\n".join(lines)


def certificate_line(c: dict) -> str:
    """One line: the verdict of a certificate with its gap and stated tolerance.

    Parameters
    ----------
    c : dict
        An ``Estimate.certificate`` (:func:`npoint.core.certificate_dict`).

    Returns
    -------
    str
    """
    tol = f"tolerance {c['tol_rel']:.0e}·cost + {c['tol_abs']:.1e}"
    if c["certified"]:
        return (f"certificate ({c['formulation']}): CERTIFIED globally optimal — proved gap "
                f"{c['gap_abs']:.2e} ({c['gap_rel']:.1e} relative) within {tol}")
    return (f"certificate ({c['formulation']}): not certified ({c['reason']}: "
            f"{c.get('reason_text', '')}); gap {c['gap_abs']:.2e}, {tol}")
