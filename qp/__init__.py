"""Quadratic programs apart from the problems that pose them (installed as ``longtake.qp``).

:class:`QuadraticProgram` is the value type (``min 1/2 x^T P x + q^T x  s.t.  G x <= h, A x = b``,
checked on construction); each backend is a module of its own:

* :mod:`.kkt`: direct KKT solves on a working set (dense, sparse, or banded through the Cholesky
  factor of a banded P) and the primal active-set polish built on them;
* :mod:`.goldfarb_idnani`: the Goldfarb-Idnani dual active-set method, its loop written once
  over a working-set interface (direction, add, drop);
* :mod:`.dual_active_set`: that method warm-started from an active set, its KKT systems through
  a Schur complement (:class:`SchurWorkingSet`), or banded in knot order
  (:class:`~.interleaved_kkt.BandedWorkingSet`);
* :mod:`.interleaved_kkt`: KKT systems of changing working sets for a banded P and local rows,
  the multipliers interleaved with the variables (one banded LU, updated by bordering);
* :mod:`.workspace`: :class:`QPWorkspace`, the cascade of these methods for a QP solved again
  and again (banded dual active set, warm polish, dense dual active set or OSQP and polish, the
  Schur-complement form) and its warm starts under one key;
* :mod:`.daqp_backend`: DAQP, a dual active-set solver in C, set up once and warm-started;
* :mod:`.osqp_backend`: OSQP set up once, updated and warm-started;
* :mod:`.lapack`: the LAPACK routines they call directly.

The layer knows nothing of planning or control: ``longtake.qp <- planning <- control``.
"""
from .daqp_backend import DaqpResult, DaqpWorkspace, solve_daqp
from .dual_active_set import SchurWorkingSet, dual_active_set, dual_active_set_banded, solve_dual_active_set
from .errors import InfeasibleError, NotConvergedError, ProblemError, QPError, SolverError
from .goldfarb_idnani import DualWorkingSet, goldfarb_idnani
from .interleaved_kkt import BandedWorkingSet, InterleavedKKT, KKTWorkingSet
from .kkt import BandedKKT, bandwidth, kkt_on_active_set, polish_active_set, solve_kkt
from .osqp_backend import OsqpResult, OsqpWorkspace, solve_osqp
from .problem import QuadraticProgram, Solution
from .workspace import OsqpState, QPWorkspace

__all__ = [
    "BandedKKT", "BandedWorkingSet", "DaqpResult", "DualWorkingSet", "SchurWorkingSet", "goldfarb_idnani", "DaqpWorkspace", "InfeasibleError", "InterleavedKKT", "KKTWorkingSet", "NotConvergedError", "OsqpResult", "OsqpState", "OsqpWorkspace", "ProblemError", "QPWorkspace", "QPError", "QuadraticProgram",
    "Solution", "SolverError", "bandwidth", "dual_active_set", "dual_active_set_banded", "kkt_on_active_set", "polish_active_set",
    "solve_daqp", "solve_dual_active_set", "solve_kkt", "solve_osqp",
]
