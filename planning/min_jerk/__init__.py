"""The minimum-jerk QP (1) for given times of flight (Sec. III-A).

- :mod:`.problem`: :class:`MinJerkProblem` (knots, fixed states, corridors, speed bounds,
  floors) and :class:`MinJerkSolution`, and :func:`problem_from_plan`;
- :mod:`.hermite`: the quintic Hermite basis of the knot variables (jerk cost, positions);
- :mod:`.assembly`: the QP in the knot variables (fixed variables eliminated), dense or sparse;
- :mod:`.solver`: :class:`MinJerkSolver`, the cutting-plane rounds (corridor checkpoints,
  knot-speed and ground cuts), each QP solved by a :class:`longtake.qp.QPWorkspace`;
- :mod:`.cuts`: the cutting planes it adds (corridor checkpoints, knot-speed cuts) and inherits;
- :mod:`.joint`: the block-by-block finish of a problem solved as one QP that separates at its
  interior stops.
"""
from .problem import KnotKind, MinJerkError, MinJerkProblem, MinJerkSolution, problem_from_plan
from .solver import DENSE_MAX_VARS, MinJerkSolver, solve_min_jerk

__all__ = ["DENSE_MAX_VARS", "KnotKind", "MinJerkError", "MinJerkProblem", "MinJerkSolution", "MinJerkSolver",
           "problem_from_plan", "solve_min_jerk"]
