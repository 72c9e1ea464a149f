"""The minimum-jerk QP (1) for given times of flight (Sec. III-A).

- :mod:`.problem`: :class:`MinJerkProblem` (knots, fixed states, corridors, speed bounds,
  floors) and :class:`MinJerkSolution`, and :func:`problem_from_plan`;
- :mod:`.assembly`: the QP in the knot variables (fixed variables eliminated), dense or sparse;
- :mod:`.solver`: :class:`MinJerkSolver`, the cutting-plane rounds (corridor checkpoints,
  knot-speed and ground cuts) over the QP and its fallbacks;
- :mod:`.banded`, :mod:`.joint`, :mod:`.warm`: the banded dual active set, the block-by-block
  finish of a problem that separates at stops, and the warm starts of later rounds.
"""
from .problem import KnotKind, MinJerkError, MinJerkProblem, MinJerkSolution, problem_from_plan
from .solver import DENSE_MAX_VARS, MinJerkSolver, solve_min_jerk

__all__ = ["DENSE_MAX_VARS", "KnotKind", "MinJerkError", "MinJerkProblem", "MinJerkSolution", "MinJerkSolver",
           "problem_from_plan", "solve_min_jerk"]
