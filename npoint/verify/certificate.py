"""Lagrangian dual certificates of global optimality, proved in exact arithmetic.

For ``min xᵀC₀x s.t. xᵀAᵢx = bᵢ`` (Eq. (14)) and any λ, if ``Q(λ) + δI ≻ 0`` then every
feasible x has ``xᵀC₀x = xᵀQ(λ)x + bᵀλ ≥ bᵀλ − δ‖x‖²`` and ``‖x‖² ≤ r²`` on the feasible set
(``Formulation.feasible_norm2``), so ``f* ≥ L = bᵀλ − δr²``. An exactly feasible rational
point near the pose (Cayley rotation, stereographic unit vector) gives ``f* ≤ U``. The pose is
*certified* when the exact gap ``U − L ≤ tol_rel·U + tol_abs``. λ and δ are proposed in
floating point — by the compiled core at the pose (``adjugate``: its rigorous certificate's
λ, δ, reused as they are when the pose is an :class:`~npoint.Estimate`), by stationarity
(:mod:`.multipliers`, other formulations) or by the caller — and *proved* by an exact LDLᵀ
of Q(λ) + δI over ℚ of the exact data matrix of the given float bearings.

A saved certificate is evidence handed to others (DESIGN.md): every field a reader sees is
re-derived by :func:`check` from the exact data in the file — the floats are the correctly
rounded exact values —, the tolerances are bounded, and digests bind it to its data and to
the formulation's constraint matrices.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from npoint import formulations
from npoint.geometry import check_rotation, decompose, rotation_error_deg

from . import exact as ex
from .subset import check_data, index_problems, is_number, subset_problems

FORMAT = "npoint-certificate/3"
"""The format of saved certificates, ``"npoint-certificate/3"`` (its JSON Schema:
docs/certificate.schema.json); :meth:`Certificate.from_dict` refuses any other.
"""
MIN_POINTS = 8
"""The smallest problem a certificate may be about (``certify`` refuses fewer than 8 matches
with positive weight): below, the pose is not determined and any matches would 'certify'."""
OLD_FORMATS = ("npoint-certificate/1", "npoint-certificate/2")
"""Earlier formats: refused with a message that says so (their tolerance rules differ)."""
MAX_TOL_REL = 1e-3
"""Largest relative tolerance :func:`check` accepts: a certificate whose gap may be 0.1 % of
the cost is the loosest statement still called "optimal" here."""
MAX_TOL_ABS = 1e-9
"""Largest absolute tolerance :func:`check` accepts, per unit of Σᵢ min(wᵢ, w_med) (1000× the
cap of the automatic tolerance, docs/notes/rigour.md §5)."""


class CertificateFormatError(ValueError):
    """A certificate file that cannot be read as a certificate (not a proof failure).

    A ``ValueError``: missing file contents, invalid JSON, another format, missing or malformed
    fields.
    """


def _hex(x: float) -> str:
    return float(x).hex()


def _from_hex(s) -> Fraction:
    if isinstance(s, str) and s.startswith(("0x", "-0x")):
        return Fraction(float.fromhex(s))
    return ex.to_fraction(s)


def data_digest(f1: np.ndarray, f2: np.ndarray, weights: np.ndarray | None) -> str:
    """SHA-256 of the float64 unit bearings and weights a certificate is about.

    Parameters
    ----------
    f1, f2 : (N, 3) ndarray
        Unit bearings (as normalised by npoint).
    weights : (N,) ndarray or None
        Weights.

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    h = hashlib.sha256(b"npoint-data/1")
    h.update(np.int64(len(f1)).tobytes())
    for a in (f1, f2):
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    h.update(b"none" if weights is None else np.ascontiguousarray(weights, dtype="<f8").tobytes())
    return h.hexdigest()


def formulation_digest(name: str) -> str:
    """SHA-256 of a formulation's constraint matrices Aᵢ and right-hand sides bᵢ.

    Parameters
    ----------
    name : str
        The formulation.

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    form = formulations.get(name)
    h = hashlib.sha256(b"npoint-formulation/1" + form.name.encode())
    h.update(np.ascontiguousarray(form.A, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(form.b, dtype="<f8").tobytes())
    return h.hexdigest()


def _weight_scale(w: np.ndarray | None, n: int) -> float:
    """Σᵢ min(wᵢ, w_med) over positive weights (N without weights): the unit of tol_abs."""
    if w is None:
        return float(n)
    pos = np.sort(w[w > 0])
    return float(np.minimum(pos, pos[len(pos) // 2]).sum()) if len(pos) else 0.0


@dataclass
class Certificate:
    """A verdict and the exact data that prove it (:func:`check` re-derives every field).

    ``R``, ``t`` are the certified pose: the correctly rounded floats of the exactly feasible
    rational point the cost ``cost`` (= U) is evaluated at; ``lower_bound`` (= L) is proved for
    every feasible point. ``subset`` says on which matches the proof holds when it is not all
    of them (e.g. the consensus of a robust pose). The saved form is docs/certificate.schema.json.

    Attributes
    ----------
    certified : bool
        Exact gap U − L ≤ ``tol_rel · U + tol_abs``.
    formulation : str
        The relaxation whose Lagrangian dual gives L.
    R : (3, 3) ndarray
        Certified rotation.
    t : (3,) ndarray
        Certified unit translation.
    cost : float
        U, the exact cost of Eq. (7) (weighted: Eq. (13)), correctly rounded.
    lower_bound : float or None
        L = max(bᵀλ − δ‖x‖², 0) (the cost is never negative), or None when no bound was
        proved; ``exact["lower_bound"]`` is the dual bound bᵀλ − δ‖x‖² itself.
    gap_abs, gap_rel : float
        U − L and (U − L)/U (inf without a bound).
    tol_rel, tol_abs : float
        The tolerance (bounded by :data:`MAX_TOL_REL`, :data:`MAX_TOL_ABS`, and ``tol_abs`` by
        :func:`npoint.core.tol_abs_bound`: at most 1e-3 · U, or U when every residual is at
        most 1e-10 — an exact fit).
    n : int
        Correspondences of the problem.
    data_digest, formulation_digest : str
        Bind the certificate to its data and to the formulation's Aᵢ.
    multiplier_source : str
        Where the floating-point λ came from.
    pose_moved_deg : float
        How far the given R was projected onto SO(3).
    subset : dict or None
        The consensus description (``kind``, ``n_total``, ``threshold``, ``rule``, ``weights``).
    diagnostics : dict
        Floating-point values, not part of the proof.
    exact : dict
        The proof: hexadecimal bearings, weights, λ, δ, the rational point, L and U as fractions.

    References
    ----------
    J. Zhao, TPAMI 2020, Eq. (14) and (19) (Lagrangian duality); DESIGN.md, "Certificates".
    """

    certified: bool
    formulation: str
    R: np.ndarray
    t: np.ndarray
    cost: float
    lower_bound: float | None
    gap_abs: float
    gap_rel: float
    tol_rel: float
    tol_abs: float
    n: int
    data_digest: str
    formulation_digest: str
    multiplier_source: str
    pose_moved_deg: float = 0.0
    subset: dict | None = None
    diagnostics: dict = field(default_factory=dict)
    exact: dict = field(default_factory=dict, repr=False)

    @property
    def allowed_gap(self) -> float:
        """``tol_rel · cost + tol_abs``: the largest gap the verdict accepts."""
        return self.tol_rel * self.cost + self.tol_abs

    @property
    def tolerance_text(self) -> str:
        """The tolerance as a formula with its value for this certificate."""
        return (f"gap ≤ {self.tol_rel:.0e} × cost + {self.tol_abs:.3e} "
                f"(= {self.allowed_gap:.3e} here)")

    @property
    def scope_text(self) -> str:
        """On which correspondences the proof holds, in words: all N, or K of N (the rule)."""
        if self.subset is None:
            return f"all {self.n} correspondences"
        s = self.subset
        note = {"unverified": "; its weights are the estimate's, not re-derivable",
                "robust estimate": "; Sampson weights at the pose within "
                                   f"{100 * s.get('weight_correction', 0.0):.1f} %"}.get(
                                       s["weights"], "")
        zero = self._zero_weights()
        if zero:
            note += f"; {zero} of them with weight 0"
        if s["kind"] == "consensus":  # built from the fields check re-derives, not free text
            what = f"consensus: Sampson error < {s['threshold']:.3e} rad at the certified pose"
        else:
            what = f"a given list, not a rule; recorded as: {s['rule']}"
        return f"{self.n} of {s['n_total']} correspondences ({what}{note})"

    def _zero_weights(self) -> int:
        w = self.exact.get("weights")
        return 0 if w is None else sum(float.fromhex(v) == 0.0 for v in w)

    @property
    def weighted(self) -> bool:
        """Whether the problem is the weighted one of Eq. (13) (else Eq. (7))."""
        return self.exact.get("weights") is not None

    @property
    def problem_text(self) -> str:
        """The objective the proof is about, in words: Eq. (7), or Eq. (13) and whose weights."""
        if not self.weighted:
            return "the algebraic error (Eq. (7))"
        whose = {"robust estimate": "the robust estimate's Sampson weights",
                 "unverified": "the robust estimate's weights, not re-derivable"}.get(
                     (self.subset or {}).get("weights"), "the data's weights")
        return f"the weighted algebraic error (Eq. (13), {whose})"

    @property
    def verdict(self) -> str:
        """The verdict in one sentence, with the problem, the scope, the gap and the tolerance."""
        w = f" for {self.problem_text}" if self.weighted else ""
        if self.certified:
            return (f"certified globally optimal{w} for formulation {self.formulation} on "
                    f"{self.scope_text}: gap {self.gap_abs:.3e} ({self.gap_rel:.2e} relative), "
                    f"tolerance {self.tolerance_text}")
        if self.lower_bound is None:
            return (f"NOT certified{w} with formulation {self.formulation} on "
                    f"{self.scope_text}: no proved lower bound")
        if self.lower_bound == 0.0:
            return (f"NOT certified{w} with formulation {self.formulation} on "
                    f"{self.scope_text}: the multipliers prove no positive lower bound at this "
                    f"pose (cost {self.cost:.3e}); tolerance {self.tolerance_text}")
        return (f"NOT certified{w} with formulation {self.formulation} on {self.scope_text}: the "
                f"pose's cost exceeds the proved lower bound by {self.gap_abs:.3e} "
                f"({self.gap_rel:.2e} relative); tolerance {self.tolerance_text}")

    def to_dict(self) -> dict:
        """The JSON object of format :data:`FORMAT` (see docs/certificate.schema.json).

        Returns
        -------
        dict
        """
        d = asdict(self)
        d["R"], d["t"] = np.asarray(self.R).tolist(), np.asarray(self.t).tolist()
        for k in _NO_BOUND_FIELDS:  # strict JSON: null, not Infinity, where nothing was proved
            if not np.isfinite(d[k]):
                d[k] = None
        d["format"] = FORMAT
        return d

    def to_json(self, path: str | Path | None = None) -> str:
        """The certificate as JSON text, also written to ``path`` when given.

        Parameters
        ----------
        path : str or Path, optional
            File to write.

        Returns
        -------
        str
        """
        s = json.dumps(self.to_dict(), indent=1, allow_nan=False)
        if path is not None:
            Path(path).write_text(s + "\n")
        return s

    def save(self, path: str | Path) -> Path:
        """Write the certificate as JSON (re-check it later with :func:`check`).

        Parameters
        ----------
        path : str or Path
            File to write.

        Returns
        -------
        Path
        """
        self.to_json(path)
        return Path(path)

    @classmethod
    def from_dict(cls, d: dict) -> Certificate:
        """The certificate of a JSON object written by :meth:`to_dict`.

        It is read, not checked: :func:`check` decides whether it is a proof.

        Parameters
        ----------
        d : dict
            A :data:`FORMAT` object.

        Returns
        -------
        Certificate

        Raises
        ------
        CertificateFormatError
            Another format, missing fields, non-numeric R or t.
        """
        if isinstance(d, dict) and d.get("format") in OLD_FORMATS:
            raise CertificateFormatError(
                f"written by an older npoint ({d['format']}): its tolerance rule is not this "
                f"version's ({FORMAT}: tol_abs ≤ 1e-3·cost, L ≥ 0, consensus re-derived); "
                "certify the pose again")
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise CertificateFormatError(f"not an {FORMAT} certificate")
        names = [f for f in cls.__dataclass_fields__]
        missing = [k for k in names if k not in d and k not in ("pose_moved_deg", "subset",
                                                                 "diagnostics")]
        if missing:
            raise CertificateFormatError(f"certificate lacks field(s): {', '.join(missing)}")
        kw = {k: d[k] for k in names if k in d}
        for k in _NO_BOUND_FIELDS:
            if kw[k] is None:
                kw[k] = float("inf")
        try:
            kw["R"], kw["t"] = np.asarray(d["R"], dtype=float), np.asarray(d["t"], dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise CertificateFormatError("R and t must be numeric arrays") from None
        _check_types(kw)
        return cls(**kw)

    @classmethod
    def from_json(cls, path: str | Path) -> Certificate:
        """Read a certificate file (not checked: see :func:`check`).

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        Certificate

        Raises
        ------
        FileNotFoundError, CertificateFormatError
        """
        return cls.from_dict(load(path))


def _check_types(kw: dict) -> None:
    """The types a certificate's fields must have (a file is data: nothing is assumed)."""
    bad = []
    if not isinstance(kw["certified"], bool):
        bad.append("certified must be true or false")
    if not isinstance(kw["n"], int) or isinstance(kw["n"], bool) or kw["n"] < MIN_POINTS:
        bad.append(f"n must be an integer ≥ {MIN_POINTS} (the smallest problem certified)")
    for k in ("cost", "tol_rel", "tol_abs", "gap_abs", "gap_rel", "pose_moved_deg"):
        if k in kw and not is_number(kw[k]):
            bad.append(f"{k} must be a number")
    if kw.get("lower_bound") is not None and not is_number(kw["lower_bound"]):
        bad.append("lower_bound must be a number or null")
    for k in ("formulation", "data_digest", "formulation_digest", "multiplier_source"):
        if not isinstance(kw[k], str):
            bad.append(f"{k} must be a string")
    if not isinstance(kw.get("diagnostics", {}), dict) or not isinstance(kw["exact"], dict):
        bad.append("diagnostics and exact must be objects")
    if kw["R"].shape != (3, 3) or kw["t"].shape != (3,):
        bad.append("R must be 3×3 and t a 3-vector")
    sub = kw.get("subset")
    if sub is not None:
        bad += subset_problems(sub, kw["n"])
    if isinstance(kw["exact"], dict) and (sub is None) != ("subset_indices" not in kw["exact"]):
        bad.append("subset and exact.subset_indices must be given together")
    if bad:
        raise CertificateFormatError("; ".join(bad))


_NO_BOUND_FIELDS = ("gap_abs", "gap_rel")
"""Fields that are +inf in memory and null in the file when no lower bound was proved."""


def load(path: str | Path) -> dict:
    """The JSON object of a certificate file, or a clear error.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict

    Raises
    ------
    FileNotFoundError
        No such file.
    CertificateFormatError
        Unreadable, not JSON, nested too deeply, or not of format :data:`FORMAT`.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CertificateFormatError(f"{path}: unreadable ({exc})") from None
    try:
        d = json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise CertificateFormatError(f"{path}: invalid JSON ({exc.msg})") from None
    except RecursionError:
        raise CertificateFormatError(f"{path}: JSON nested too deeply") from None
    except _DuplicateKey as exc:
        raise CertificateFormatError(f"{path}: key {exc} appears twice in one object (readers "
                                     "disagree on which one counts)") from None
    if isinstance(d, dict) and d.get("format") in OLD_FORMATS:
        return d  # Certificate.from_dict says why it is refused
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        hint = (" (a robust estimate? certify it with `npoint certify` first)"
                if isinstance(d, dict) and "consensus" in d else "")
        raise CertificateFormatError(f"{path}: not an {FORMAT} file{hint}")
    return d


class _DuplicateKey(Exception):
    pass


def _unique_keys(pairs):
    d = {}
    for k, v in pairs:
        if k in d:
            raise _DuplicateKey(repr(k))
        d[k] = v
    return d


# ------------------------------------------------------------------------------ certify

def _pose(pose, f1, f2):
    """(R, t, angle the projection onto SO(3) moved R, Estimate or None)."""
    from npoint.estimate import Estimate

    est = pose if isinstance(pose, Estimate) else None
    if hasattr(pose, "R") and hasattr(pose, "t"):
        R, t = np.asarray(pose.R, dtype=float), np.asarray(pose.t, dtype=float)
    elif isinstance(pose, tuple) and len(pose) == 2:
        R, t = (np.asarray(p, dtype=float) for p in pose)
        if R.shape != (3, 3) or t.shape != (3,):
            raise ValueError("pose (R, t) must be a (3, 3) rotation and a 3-vector")
    else:
        E = np.asarray(pose, dtype=float)
        if E.shape != (3, 3):
            raise TypeError("pose must be an Estimate, an (R, t) pair or a 3×3 essential matrix")
        if not np.all(np.isfinite(E)) or not np.any(E):
            raise ValueError("E must be finite and non-zero")
        d = decompose(E, f1, f2)
        R, t = d.R, d.t
    if not (np.all(np.isfinite(t)) and np.linalg.norm(t) > 0):
        raise ValueError("t must be a finite non-zero vector")
    Rp = check_rotation(R)  # ValueError if not within 1e-4 of SO(3)
    return Rp, t / np.linalg.norm(t), rotation_error_deg(R, Rp), est


def _proposal(form, prob, R, t, est, lam, tol_rel, tol_abs):
    """Float λ (units of C), δ and the automatic tol_abs, and where λ came from."""
    from npoint import core

    if lam is not None:
        lam = np.asarray(lam, dtype=float)
        if lam.shape != (form.m,) or not np.all(np.isfinite(lam)):
            raise ValueError(f"lam must be {form.m} finite numbers for formulation {form.name}")
    *_, lam_core, s = core.run_one(
        prob.f1, prob.f2, prob.weights, init=(R, t),
        options=core.CoreOptions(max_iter=0, tol_rel=tol_rel, tol_abs=tol_abs))
    cc = core.certificate_from(s, lam_core.tolist())
    auto_abs = cc["tol_abs"]
    if lam is not None:
        return lam, None, auto_abs, "given"
    if form.name == "adjugate":
        if est is not None and est.certificate and "lam" in est.certificate:
            c = est.certificate
            return np.asarray(c["lam"]), c["delta"], auto_abs, "the estimate's certificate"
        delta = cc["delta"] if cc["reason"] != "no bound" and cc["delta"] > 0 else None
        return np.asarray(cc["lam"]), delta, auto_abs, "core at the pose"
    from .multipliers import stationary_multipliers

    m = stationary_multipliers(form, form.objective(prob.C_scaled), form.lift(R, t))
    return m.lam * prob.scale, None, auto_abs, "stationarity"


def _exact_point(form, R, t):
    base, c = ex.rational_rotation(R)
    pole, uv = ex.rational_unit(t)
    Rq, tq = ex.rotation_from(base, c), ex.unit_from(pole, uv)
    rec = {"base": int(base), "c": [_hex(float(v)) for v in c], "pole": int(pole),
           "uv": [_hex(float(v)) for v in uv]}
    return Rq, tq, exact_lift(form.name, Rq, tq), rec


def exact_lift(name: str, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The lift of an exact rational pose for formulation ``name`` (object array).

    Parameters
    ----------
    name : str
        The formulation.
    R : (3, 3) object ndarray
        An exact rational rotation.
    t : (3,) object ndarray
        An exact rational unit vector.

    Returns
    -------
    (n,) object ndarray
    """
    return np.concatenate(formulations.lift_parts(name, ex.skew(t).dot(R), R, t))


def _exact_bounds(form, C, lam_q, delta_q, x_q):
    A = ex.fractions(form.A)
    C0 = np.full((form.n, form.n), Fraction(0), dtype=object)
    C0[:9, :9] = C
    Q = C0 - np.tensordot(np.array(lam_q, dtype=object), A, axes=1)
    pd = ex.is_positive_definite(Q + delta_q * ex.eye(form.n))
    b = ex.fractions(form.b)
    lower = sum(bi * li for bi, li in zip(b, lam_q, strict=True)) - delta_q * form.feasible_norm2
    feasible = all(ex.quad(x_q, A[i]) == b[i] for i in range(form.m))
    return pd, lower, ex.quad(x_q, C0), feasible


def _effective(lower):
    """The proved lower bound of the minimum: the dual bound, or 0 when that is below 0 (the
    cost Σ wᵢ(mᵢᵀe)² with wᵢ ≥ 0 is never negative)."""
    return None if lower is None else max(lower, Fraction(0))


def _tol_abs_bound(f1, f2, w, R, t, upper, *, lenient: bool = False) -> Fraction:
    """:func:`npoint.core.tol_abs_bound` at the certified pose, as a Fraction. ``lenient``
    (for :func:`check`): a largest residual within 1e-6 (relative) of the exact-fit threshold
    counts as inside, so that another machine's last-bit rounding of the residuals cannot
    turn a genuine certificate invalid."""
    from npoint import core

    rmax = core.residual_max(f1, f2, w, np.asarray(R, float), np.asarray(t, float))
    return Fraction(core.tol_abs_bound(float(upper), rmax * (1 - 1e-6) if lenient else rmax))


def core_bound_words() -> str:
    """How :func:`_tol_abs_bound` is written in messages."""
    from npoint import core

    return (f"{core.TOL_ABS_MAX_REL:g}·cost, or the cost when every residual is ≤ "
            f"{core.EXACT_FIT_RESIDUAL:g}")


def _gap(lower, upper):
    lower = _effective(lower)
    if lower is None:
        return None, None
    gap = upper - lower
    rel = gap / upper if upper > 0 else (Fraction(0) if gap <= 0 else None)
    return gap, rel


def certify(
    f1,
    f2,
    pose,
    *,
    weights=None,
    formulation: str = "adjugate",
    tol_rel: float = 1e-6,
    tol_abs: float | None = None,
    lam: np.ndarray | None = None,
    subset: dict | None = None,
) -> Certificate:
    """Certify (or not) that ``pose`` minimises the algebraic error (Eq. (7)) globally.

    The lower bound and the cost are exact; floating point only proposes λ and δ.

    Parameters
    ----------
    f1, f2 : (N, 3) array
        Bearings.
    pose : Estimate, (R, t) or (3, 3) array
        An :class:`npoint.Estimate`, an ``(R, t)`` pair (R a rotation to 1e-4, projected onto
        SO(3); the angle moved is reported) or a 3×3 E (decomposed by cheirality).
    weights : (N,) array, optional
        Weights (Eq. (13)).
    formulation : str
        The relaxation whose dual certifies (default ``adjugate``, the tightest).
    tol_rel, tol_abs : float
        Certified when the exact gap ≤ ``tol_rel·U + tol_abs``; ``tol_abs=None``: the core's
        automatic tolerance for this data (docs/notes/rigour.md §5). Bounded by
        :data:`MAX_TOL_REL` and :data:`MAX_TOL_ABS` (larger values raise); ``tol_abs`` (given
        or automatic) is then lowered to :func:`npoint.core.tol_abs_bound` of the exact cost
        (1e-3 · U, or U for an exact fit) and the certificate records the value used.
    lam : array, optional
        Multipliers to prove (units of C), e.g. an SDP's dual λ*.
    subset : dict, optional
        Description of the matches when they are a subset of a larger set (kept in the
        certificate, with ``indices`` moved to the exact data; see
        :func:`npoint.verify.consensus.certify_consensus`).

    Returns
    -------
    Certificate

    Raises
    ------
    TypeError, ValueError
        Malformed data or pose, a pose that is not a rotation, tolerances out of range.

    References
    ----------
    J. Zhao, TPAMI 2020, Eq. (7), (14), (19); for ``adjugate``: García-Salguero et al., JMIV
    2022.

    Examples
    --------
    >>> import npoint
    >>> from npoint import verify
    >>> sc = npoint.make_scene(60, 0.5, seed=1)
    >>> cert = verify.certify(sc.f1, sc.f2, npoint.solve(sc.f1, sc.f2))
    >>> cert.certified, cert.scope_text
    (True, 'all 60 correspondences')
    >>> bool(verify.check(cert))
    True
    """
    from npoint import core
    from npoint.problem import Problem

    core.check_tolerances(tol_rel, tol_abs)
    form = formulations.get(formulation)
    prob = Problem.from_bearings(f1, f2, weights)
    if tol_rel > MAX_TOL_REL:
        raise ValueError(f"tol_rel must be ≤ {MAX_TOL_REL:g}, got {tol_rel!r}")
    cap = MAX_TOL_ABS * _weight_scale(prob.weights, prob.n)
    if tol_abs is not None and tol_abs > cap:
        raise ValueError(f"tol_abs must be ≤ {cap:.3e} ({MAX_TOL_ABS:g} per unit weight) for "
                         f"this data, got {tol_abs!r}")
    R, t, moved, est = _pose(pose, prob.f1, prob.f2)
    lam_f, delta_f, auto_abs, source = _proposal(form, prob, R, t, est, lam, tol_rel, tol_abs)
    tol_abs = auto_abs if tol_abs is None else float(tol_abs)
    Rq, tq, x_q, point = _exact_point(form, R, t)
    C = ex.exact_data_matrix(prob.f1, prob.f2, prob.weights)
    lam_q = [Fraction(float(v)) for v in lam_f]
    if delta_f is None:  # from the float spectrum; the exact LDLᵀ below decides
        Q = form.objective(prob.C) - (np.asarray(lam_f) @ form.A_flat).reshape(form.n, form.n)
        w = np.linalg.eigvalsh(Q)
        delta_f = 2.0 * max(0.0, -float(w[0])) + 4 * form.n * np.finfo(float).eps * float(
            np.abs(w).max())
    delta = float(delta_f)
    lower = None
    for _ in range(8):  # grow the proposal until the exact LDLᵀ proves it…
        pd, lo, upper, feasible = _exact_bounds(form, C, lam_q, Fraction(delta), x_q)
        if pd:
            lower = lo
            break
        delta = max(16.0 * delta, 1e-300)
    if lower is not None:  # …then try smaller shifts: the bound improves by ‖x‖²·Δδ
        for _ in range(3):
            smaller = delta / 16.0
            pd, lo, _, _ = _exact_bounds(form, C, lam_q, Fraction(smaller), x_q)
            if not pd:
                break
            delta, lower = smaller, lo
    if not feasible:  # pragma: no cover - the rational point is feasible by construction
        raise RuntimeError("internal error: rational point is not exactly feasible")
    Rf = np.array([[float(v) for v in row] for row in Rq])
    tf = np.array([float(v) for v in tq])
    tol_abs = min(float(tol_abs),
                  float(_tol_abs_bound(prob.f1, prob.f2, prob.weights, Rf, tf, upper)))
    gap, rel = _gap(lower, upper)
    ok = gap is not None and gap <= Fraction(tol_rel) * upper + Fraction(tol_abs)
    exact = {
        "f1": [[_hex(v) for v in row] for row in prob.f1],
        "f2": [[_hex(v) for v in row] for row in prob.f2],
        "weights": None if prob.weights is None else [_hex(v) for v in prob.weights],
        "lam": [_hex(float(v)) for v in lam_q], "delta": _hex(delta), "point": point,
        "lower_bound": None if lower is None else ex.frac_str(lower),
        "cost": ex.frac_str(upper),
    }
    if subset is not None:
        exact["subset_indices"] = [int(i) for i in subset.pop("indices")]
    return Certificate(
        certified=bool(ok), formulation=form.name, R=Rf, t=tf, cost=float(upper),
        lower_bound=None if lower is None else float(_effective(lower)),
        gap_abs=float("inf") if gap is None else float(gap),
        gap_rel=float("inf") if rel is None else float(rel),
        tol_rel=float(tol_rel), tol_abs=float(tol_abs), n=prob.n,
        data_digest=data_digest(prob.f1, prob.f2, prob.weights),
        formulation_digest=formulation_digest(form.name), multiplier_source=source,
        pose_moved_deg=float(moved), subset=subset,
        diagnostics={"note": "floating-point values, not part of the proof",
                     "delta_float_proposal": float(delta_f),
                     "stationarity_residual": _stationarity(form, prob, lam_f, R, t)},
        exact=exact)


def _stationarity(form, prob, lam, R, t) -> float:
    """‖Q(λ)x̂‖ / tr C at the pose: zero (to rounding) iff λ satisfies Eq. (19)'s stationarity."""
    Q = form.objective(prob.C) - (np.asarray(lam) @ form.A_flat).reshape(form.n, form.n)
    return float(np.linalg.norm(Q @ form.lift(R, t)) / prob.scale)


# -------------------------------------------------------------------------------- check

@dataclass
class CheckResult:
    """Outcome of :func:`check`: ``valid`` (truthy) when every field follows from the proof,
    with the reasons it does not otherwise.

    Attributes
    ----------
    valid : bool
        Every field of the certificate follows from its exact data (and fits ``data``).
    certified : bool
        Valid and certified.
    reasons : list of str
        What does not follow, when not valid.
    tol_rel, tol_abs : float or None
        The certificate's tolerances.
    certificate : Certificate or None
        The certificate read.
    data_checked : bool
        The certificate was checked against the data (``check(…, data=…)``): only then is the
        scope of a subset certificate (which matches, the consensus rule, the weights)
        confirmed.
    """

    valid: bool
    certified: bool
    reasons: list[str]
    tol_rel: float | None = None
    tol_abs: float | None = None
    certificate: Certificate | None = None
    data_checked: bool = False

    def __bool__(self) -> bool:
        return self.valid

    def summary(self) -> str:
        """One line: ``valid: CERTIFIED; tolerance …; scope …`` or ``INVALID: reasons``.

        Returns
        -------
        str
        """
        if self.valid:
            c = self.certificate
            verdict = "CERTIFIED" if self.certified else "not certified (consistent)"
            note = ("" if self.data_checked or c.subset is None else
                    " — the scope was not checked against the data (give the data: --data)")
            return (f"valid: {verdict}; tolerance {c.tolerance_text}; scope {c.scope_text}"
                    f"{note}")
        return "INVALID: " + "; ".join(self.reasons)


def _floats_equal(stored, exact_values) -> bool:
    a = np.asarray(stored, dtype=float).ravel()
    b = np.array([float(v) for v in np.asarray(exact_values, dtype=object).ravel()])
    return a.shape == b.shape and bool(np.all(a == b))


def check(cert: str | Path | dict | Certificate, data=None) -> CheckResult:
    """Re-verify a saved certificate from its exact data alone (no solver, no floats).

    Parameters
    ----------
    cert : str, Path, dict or Certificate
        A certificate file, its JSON object, or a Certificate.
    data : optional
        The correspondences the certificate claims to be about — a path
        (``.npz``/``.json``/``.csv``), an :class:`npoint.io.Correspondences`, or ``(f1, f2)`` /
        ``(f1, f2, weights)``; they are normalised like the solver does and must have the
        certificate's digest (for a subset: contain its rows at its indices).

    Returns
    -------
    CheckResult
        False, with reasons, when the proof fails or a field does not follow from it.

    Raises
    ------
    CertificateFormatError
        (a ``ValueError``) The file is not a readable certificate.
    FileNotFoundError
        No such file.

    Examples
    --------
    >>> import npoint
    >>> from npoint import verify
    >>> sc = npoint.make_scene(40, 0.5, seed=2)
    >>> d = verify.certify(sc.f1, sc.f2, npoint.solve(sc.f1, sc.f2)).to_dict()
    >>> verify.check(d, data=(sc.f1, sc.f2)).valid
    True
    >>> d["certified"] = not d["certified"]                    # an edited verdict
    >>> verify.check(d).reasons
    ['verdict not certified does not follow from the gap and the tolerances']
    """
    if isinstance(cert, Certificate):
        d = cert.to_dict()
    elif isinstance(cert, dict):
        d = cert
    else:
        d = load(cert)
    c = Certificate.from_dict(d)
    try:
        return _check(c, data)
    except (KeyError, TypeError, ValueError, AttributeError, ZeroDivisionError, IndexError,
            OverflowError, RecursionError) as exc:
        if isinstance(exc, CertificateFormatError):
            raise
        raise CertificateFormatError(
            f"malformed exact data ({type(exc).__name__}: {exc})") from None


def _check(c: Certificate, data) -> CheckResult:
    reasons: list[str] = []
    try:
        x = c.exact
        form = formulations.get(c.formulation)
        f1 = np.array([[float.fromhex(v) for v in row] for row in x["f1"]], dtype=float)
        f2 = np.array([[float.fromhex(v) for v in row] for row in x["f2"]], dtype=float)
        w = None if x["weights"] is None else np.array([float.fromhex(v) for v in x["weights"]])
        lam_q = [_from_hex(v) for v in x["lam"]]
        delta_q = _from_hex(x["delta"])
        p = x["point"]
        Rq = ex.rotation_from(int(p["base"]), [_from_hex(v) for v in p["c"]])
        tq = ex.unit_from(int(p["pole"]), [_from_hex(v) for v in p["uv"]])
        tol_rel, tol_abs = Fraction(float(c.tol_rel)), Fraction(float(c.tol_abs))
    except (KeyError, TypeError, ValueError, AttributeError, ZeroDivisionError, IndexError,
            OverflowError) as exc:
        raise CertificateFormatError(
            f"malformed exact data ({type(exc).__name__}: {exc})") from None
    if c.subset is not None:
        reasons += index_problems(x.get("subset_indices"), c.n, c.subset["n_total"])
        if c.subset["weights"] == "unverified" and w is not None and np.any(w == 0):
            reasons.append("unverified weights may not switch listed matches off (weight 0)")
    if f1.shape != f2.shape or f1.ndim != 2 or f1.shape[1] != 3 or len(f1) != c.n:
        raise CertificateFormatError("exact data: f1, f2 must be (n, 3) with n = the field n")
    if len(lam_q) != form.m:
        raise CertificateFormatError(f"lam must have {form.m} entries for {form.name}")
    reasons += _data_problems(f1, f2, w)
    if formulation_digest(form.name) != c.formulation_digest:
        reasons.append("formulation digest does not match this version's constraint matrices")
    if data_digest(f1, f2, w) != c.data_digest:
        reasons.append("data digest does not match the data in the file")
    if data is not None:
        reasons += check_data(c, f1, f2, w, data)
    if not (0 <= c.tol_rel <= MAX_TOL_REL):
        reasons.append(f"tol_rel {c.tol_rel!r} outside [0, {MAX_TOL_REL:g}]")
    cap = MAX_TOL_ABS * _weight_scale(w, len(f1))
    if not (0 <= c.tol_abs <= cap):
        reasons.append(f"tol_abs {c.tol_abs!r} outside [0, {cap:.3e}] "
                       f"({MAX_TOL_ABS:g} per unit weight)")
    if delta_q < 0:
        reasons.append("delta is negative")
    x_q = exact_lift(form.name, Rq, tq)
    C = ex.exact_data_matrix(f1, f2, w)
    pd, lower, upper, feasible = _exact_bounds(form, C, lam_q, delta_q, x_q)
    if not feasible:
        reasons.append("the rational point is not exactly feasible")
    if upper != ex.to_fraction(x["cost"]):
        reasons.append("exact cost does not match")
    if not pd:
        lower = None
        if x["lower_bound"] is not None:
            reasons.append("Q(λ) + δI is not positive definite: the lower bound is not proved")
    elif x["lower_bound"] is None or lower != ex.to_fraction(x["lower_bound"]):
        reasons.append("exact lower bound does not match")
    bound = _tol_abs_bound(f1, f2, w, c.R, c.t, upper, lenient=True)
    if tol_abs > bound:
        reasons.append(f"tol_abs {c.tol_abs!r} exceeds its bound ({core_bound_words()}) = "
                       f"{float(bound):.3e} for this cost: an absolute tolerance that large "
                       "proves nothing")
    gap, rel = _gap(lower, upper)
    ok = gap is not None and gap <= tol_rel * upper + tol_abs
    if not _floats_equal(c.R, Rq) or not _floats_equal(c.t, tq):
        reasons.append("R, t are not the certified (rational) pose")
    if c.cost != float(upper):
        reasons.append("cost is not the exact cost at the certified pose")
    if (c.lower_bound is None) != (lower is None) or (
            lower is not None and c.lower_bound != float(_effective(lower))):
        reasons.append("lower_bound is not the proved bound")
    if gap is not None and (c.gap_abs != float(gap) or
                            c.gap_rel != (float("inf") if rel is None else float(rel))):
        reasons.append("gap_abs / gap_rel do not follow from the bounds")
    if bool(c.certified) != bool(ok):
        reasons.append(f"verdict {'certified' if c.certified else 'not certified'} does not "
                       f"follow from the gap and the tolerances")
    return CheckResult(not reasons, bool(ok) and not reasons, reasons, c.tol_rel, c.tol_abs, c,
                       data_checked=data is not None)


UNIT_TOLERANCE = 64 * 2.0 ** -53
"""|‖f‖² − 1| allowed for a stored bearing: certify writes the rows the solver normalised."""


def _data_problems(f1, f2, w) -> list[str]:
    """The stored problem is one the solver accepts: unit bearings (the exact-fit rule and the
    tolerance are about unit rows; scaled rows would shrink every residual) and weights that
    are 0 or in the solver's range (the cost is a sum of squares only for w ≥ 0)."""
    from npoint import core

    out = []
    for name, f in (("f1", f1), ("f2", f2)):
        if not np.all(np.isfinite(f)) or np.max(np.abs(np.sum(f * f, axis=1) - 1.0),
                                                initial=0.0) > UNIT_TOLERANCE:
            out.append(f"the stored {name} rows are not unit bearings")
    if (len(f1) if w is None else int(np.sum(w > 0))) < MIN_POINTS:
        out.append(f"fewer than {MIN_POINTS} stored matches have positive weight")
    if w is not None:
        lo, hi = core.WEIGHT_RANGE
        if len(w) != len(f1) or not np.all(np.isfinite(w)) or np.any(
                (w != 0) & ((w < lo) | (w > hi))):
            out.append(f"the stored weights are not all 0 or in [{lo:g}, {hi:g}] (the cost is a "
                       "sum of squares only for non-negative weights)")
    return out
