"""Time integration of linear structural dynamics ``M ü + C u̇ + K u = f(t)``.

- :func:`wilson_theta` — Wilson-θ (default θ = 1.4, refuses θ < (1+√3)/2 unless forced);
- :func:`newmark` — Newmark-β (default average acceleration β = 1/4, γ = 1/2);
- :func:`exact_response` — exact discrete-time reference (matrix exponential, load held or
  interpolated linearly between samples), and :func:`discretize` for its matrices.

All take the load sampled at the step times and return a :class:`TimeResponse`.
"""

from railmodal.dynamics.exact import DiscreteStateSpace, discretize, exact_response
from railmodal.dynamics.newmark import newmark, newmark_step_map
from railmodal.dynamics.result import TimeResponse
from railmodal.dynamics.system import LinearSystem, linear_system, sampled_load
from railmodal.dynamics.wilson_theta import (
    THETA_STABILITY_LIMIT,
    wilson_theta,
    wilson_theta_step_map,
)

__all__ = [
    "THETA_STABILITY_LIMIT",
    "DiscreteStateSpace",
    "LinearSystem",
    "TimeResponse",
    "discretize",
    "exact_response",
    "linear_system",
    "newmark",
    "newmark_step_map",
    "sampled_load",
    "wilson_theta",
    "wilson_theta_step_map",
]
