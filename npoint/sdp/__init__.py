"""SDP backends behind one interface (one module per solver, as cvxpy keeps one per solver).

Every backend solves the relaxation (18) of a QCQP in the form Eq. (14)

    min ⟨C₀, X⟩  s.t.  ⟨Aᵢ, X⟩ = bᵢ,  X ⪰ 0,

together with its dual (19), ``max bᵀλ s.t. Q(λ) = C₀ − Σ λᵢ Aᵢ ⪰ 0``, and returns an
:class:`SDPResult` in those sign conventions whatever the solver's own are.
"""

from __future__ import annotations

from .base import SDPResult, available_backends, solve_sdp

__all__ = ["SDPResult", "available_backends", "solve_sdp"]
