"""The closed-form response as a CasADi expression, and one quiet, checked IPOPT call.

The optimal-control designs that move switch instants (settle-optimal and band-robust
saccades, :mod:`qcontrol.synth.saccade.settle`; jointly optimised pursuit timings,
:mod:`qcontrol.synth.pursuit.optimise`) need the response of a *fixed* switch pattern as
a smooth function of its instants, with exact first and second derivatives.  This module
writes the closed form of :mod:`qcontrol.simulate` (eqs 6 / 43 for the second order, eq 41
for the third) symbolically, so CasADi differentiates it exactly, and runs IPOPT
(``casadi.nlpsol``) the one way every design here uses it:

* no banner, no iteration log, no timing table on stdout (``ipopt.print_level = 0``,
  ``ipopt.sb = "yes"``, ``print_time = False``);
* deterministic: IPOPT's interior-point iterations are a pure function of the problem
  and the start point (no randomisation, single thread), so the same inputs give the
  same command;
* a failure is a :class:`SolverError` naming the task and IPOPT's return status.

CasADi is imported inside the functions, so ``import qcontrol`` stays light.

Level-coordinate response of switches ``Aᵢ`` at ``tᵢ`` from ``p0`` (modes of
:meth:`qcontrol.Plant.modes`, ``sₖ = −σₖ + jωₖ``, coefficients ``cₖ = aₖ + j bₖ``):

``y(τ) = p0 + Σᵢ Aᵢ h(max(τ − tᵢ, 0))``,
``h(d) = 1 + Σₖ e^{−σₖ d}(aₖ cos ωₖd − bₖ sin ωₖd)``  (eqs 6, 41, 43)

``h(0) = 0`` for every model here (order ≥ 2), so ``max(·, 0)`` makes the expression
continuous, and differentiable in ``tᵢ`` (``h'(0) = 0``): a switch passing a sample moves
the response smoothly.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from qcontrol.plant import Plant
from qcontrol.synth.base import SolverError

__all__ = ["NlpSolution", "SolverError", "level_expression", "modal_state_expression",
           "solve_nlp", "step_response_expression"]

#: IPOPT options shared by every design: silent, tight, bounded work
IPOPT_OPTIONS: Mapping[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.tol": 1e-10,
    "ipopt.max_iter": 500,
}

_ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def level_expression(plant: Plant, deltas: Sequence[float], times: Any, samples: Any,
                     initial_level: float = 0.0) -> Any:
    """Level coordinate at ``samples`` as a CasADi expression of the instants ``times``.

    Parameters
    ----------
    plant : Plant
        A *linear* model (apply :meth:`Plant.for_command` first); all its modes are used.
    deltas : sequence of float
        Fixed switch amplitudes ``Aᵢ`` (the pattern).
    times : casadi.SX or MX, shape (n, 1)
        Symbolic (or numeric) instants ``tᵢ``.
    samples : casadi.SX or MX or array, shape (m, 1)
        Sample instants ``τ`` (may themselves depend on decision variables).
    initial_level : float
        ``p0``.

    Returns
    -------
    casadi expression, shape (m, 1)

    Examples
    --------
    >>> import casadi as ca, numpy as np, qcontrol as qc
    >>> from qcontrol.synth.nlp import level_expression
    >>> p = qc.Plant.thesis(order=3)
    >>> t = ca.SX.sym("t", 2)
    >>> tau = np.array([0.01, 0.05])
    >>> f = ca.Function("f", [t], [level_expression(p, [2.0, 1.0], t, tau)])
    >>> tl = qc.Timeline(times=[0.0, 0.02], deltas=[2, 1])
    >>> bool(np.allclose(np.array(f([0.0, 0.02])).ravel(), qc.Response(p, tl).levels(tau)))
    True
    """
    import casadi as ca

    value = initial_level
    modes = plant.modes()
    for i, amplitude in enumerate(deltas):
        d = ca.fmax(samples - times[i], 0)
        h = 1
        for mode in modes:
            s, c = mode.pole, mode.coefficient
            # eq 6 / 41 / 43: Re(c e^{s d}) = e^{Re(s) d}(Re c cos(Im s d) − Im c sin(Im s d))
            h = h + ca.exp(s.real * d) * (c.real * ca.cos(s.imag * d) - c.imag * ca.sin(s.imag * d))
        value = value + float(amplitude) * h
    return value


def step_response_expression(plant: Plant, lags: Any) -> Any:
    """Unit-step response ``h(max(d, 0))`` elementwise on a matrix of lags ``d = τ − tᵢ``
    (eqs 6 / 41 / 43): the vectorised form, cheap to differentiate as a CasADi ``MX``.

    Examples
    --------
    >>> import casadi as ca, numpy as np, qcontrol as qc
    >>> from qcontrol.synth.nlp import step_response_expression
    >>> p = qc.Plant.thesis(order=3)
    >>> d = np.array([[-0.01, 0.0, 0.02]])
    >>> h = np.array(ca.evalf(step_response_expression(p, ca.DM(d)))).ravel()
    >>> bool(np.allclose(h, [0.0, 0.0, float(p.step_response(0.02))]))
    True
    """
    import casadi as ca

    d = ca.fmax(lags, 0)
    h = 1
    for mode in plant.modes():
        s, c = mode.pole, mode.coefficient
        h = h + ca.exp(s.real * d) * (c.real * ca.cos(s.imag * d) - c.imag * ca.sin(s.imag * d))
    return h


def modal_state_expression(pole: complex, deltas: Sequence[float], times: Any,
                           at: Any) -> tuple[Any, Any]:
    """Real and imaginary parts of ``Σᵢ Aᵢ e^{s (at − tᵢ)}`` (the modal state of
    :func:`qcontrol.simulate.modal_states` at ``at`` ≥ every ``tᵢ``).

    Examples
    --------
    >>> import casadi as ca, numpy as np, qcontrol as qc
    >>> from qcontrol.simulate import modal_states
    >>> from qcontrol.synth.nlp import modal_state_expression
    >>> p = qc.Plant.thesis()
    >>> re, im = modal_state_expression(p.poles()[0], [2.0, 1.0], ca.DM([0.0, 0.02]), 0.02)
    >>> w = modal_states(p, np.array([0.0, 0.02]), np.array([2.0, 1.0]))[-1, 0]
    >>> bool(np.isclose(float(re), w.real) and np.isclose(float(im), w.imag))
    True
    """
    import casadi as ca

    re = 0
    im = 0
    for i, amplitude in enumerate(deltas):
        d = at - times[i]
        decay = ca.exp(pole.real * d)
        re = re + float(amplitude) * decay * ca.cos(pole.imag * d)
        im = im + float(amplitude) * decay * ca.sin(pole.imag * d)
    return re, im


@dataclass(frozen=True)
class NlpSolution:
    """What IPOPT returned: the optimum ``x``, the objective ``f``, the constraint values
    ``g``, the multipliers ``lam_g`` / ``lam_x``, the status and the iteration count.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.synth.nlp import NlpSolution
    >>> NlpSolution(np.zeros(1), 0.0, np.zeros(0), np.zeros(0), np.zeros(1),
    ...             "Solve_Succeeded", 3).status
    'Solve_Succeeded'
    """

    x: np.ndarray
    f: float
    g: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    status: str
    iterations: int


def solve_nlp(task: str, x: Any, objective: Any, constraints: Any, *, x0: np.ndarray,
              lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray,
              options: Mapping[str, Any] | None = None) -> NlpSolution:
    """Minimise ``objective(x)`` s.t. ``lbg ≤ constraints(x) ≤ ubg``, ``lbx ≤ x ≤ ubx``
    with IPOPT (exact gradient, Jacobian and Hessian of the Lagrangian from CasADi).

    ``task`` names the problem in a failure: ``SolverError("<task>: IPOPT stopped with
    status '<status>' after <n> iterations ...")``.

    Examples
    --------
    >>> import casadi as ca, numpy as np
    >>> from qcontrol.synth.nlp import solve_nlp
    >>> x = ca.SX.sym("x", 2)
    >>> sol = solve_nlp("toy", x, (x[0] - 1) ** 2 + (x[1] - 2) ** 2, x[0] + x[1],
    ...                 x0=np.zeros(2), lbx=np.full(2, -9.0), ubx=np.full(2, 9.0),
    ...                 lbg=np.array([-9.0]), ubg=np.array([1.0]))
    >>> np.round(sol.x, 6).tolist(), sol.status   # projection onto x0 + x1 <= 1
    ([0.0, 1.0], 'Solve_Succeeded')
    >>> solve_nlp("toy", x, x[0], x[0] + x[1], x0=np.zeros(2), lbx=np.zeros(2),  # doctest: +ELLIPSIS
    ...           ubx=np.ones(2), lbg=np.array([3.0]), ubg=np.array([4.0]))
    Traceback (most recent call last):
    ...
    qcontrol.synth.base.SolverError: toy: IPOPT stopped with status 'Infeasible_Problem_Detected' ...
    """
    import casadi as ca

    settings = dict(IPOPT_OPTIONS)
    settings.update(options or {})
    solver = ca.nlpsol("solver", "ipopt", {"x": x, "f": objective, "g": constraints}, settings)
    result = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iterations = int(stats.get("iter_count", -1))
    if status not in _ACCEPTED:
        raise SolverError(f"{task}: IPOPT stopped with status {status!r} after {iterations} "
                          "iterations (no optimum certified); relax the constraints or change "
                          "the pattern", solver="IPOPT", status=status)
    return NlpSolution(np.array(result["x"], dtype=float).ravel(), float(result["f"]),
                       np.array(result["g"], dtype=float).ravel(),
                       np.array(result["lam_g"], dtype=float).ravel(),
                       np.array(result["lam_x"], dtype=float).ravel(), status, iterations)
