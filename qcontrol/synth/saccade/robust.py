"""Robust saccades: zero vibration *and* zero sensitivity to the frequency (ZVD-like).

§3.3 of the thesis: "it is possible to add command constraints on robustness to
variations in frequency or damping coefficient but it results in more switching of
commands and a longer settling time".  With ``R(ωn) = Σ Aᵢ e^{(ζωn + jωn√(1−ζ²)) tᵢ}``
(eqs 62–63), ``∂R/∂ωn = (ζ + j√(1−ζ²)) Σ Aᵢ tᵢ e^{(σ+jωd)tᵢ}`` and ``∂R/∂ζ`` is the same
sum times another constant, so one extra complex condition makes the residual flat in
*both* parameters at the design point:

``Σ Aᵢ e^{(κ+j)θᵢ} = 0``  and  ``Σ Aᵢ θᵢ e^{(κ+j)θᵢ} = 0``  (four real equations).

Five events give four unknown instants: isolated solutions.  For every integer pattern
of five events (in order of the objective: toggles for ``min_switches``; for ``min_time``
first the bang-bang patterns that alternate between the level bounds — the shape
Pontryagin's principle gives a time-optimal command of the oscillator and its
``ωn``-sensitivity — then every pattern up to ``|Δ| + 2·range`` toggles) the equations are
solved with :func:`scipy.optimize.root` (MINPACK ``hybr``, analytic Jacobian) from a fixed
(unscrambled Sobol) set of starting gaps, so the result is deterministic; it is the
*best found*, not a proven optimum (patterns of six or more events are not searched).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.optimize import root
from scipy.stats import qmc

from qcontrol.synth.saccade.patterns import amplitude_patterns
from qcontrol.synth.saccade.request import Draft, SaccadeDesign, SaccadeRequest, finish
from qcontrol.synth.saccade.search import Candidate, SearchLimits
from qcontrol.synth.saccade.sensitivity import max_residual
from qcontrol.synth.saccade.timing import Oscillator
from qcontrol.timeline import Timeline

#: designs the non-robust command of a request (:func:`qcontrol.synth.saccade.nominal.nominal`)
Strategy = Callable[[SaccadeRequest], "Draft | SaccadeDesign"]

__all__ = ["bang_bang_patterns", "design_zvd", "zvd_equations"]

_EVENTS = 5
_STARTS = 32
_MAX_PATTERNS = 4000


def zvd_equations(kappa: float, pattern, angles) -> np.ndarray:
    """``[Re R₀, Im R₀, Re R₁, Im R₁]``: residual and its ``ωn``-derivative conditions.

    ``R₀ = Σ Aᵢ e^{(κ+j)θᵢ}``, ``R₁ = Σ Aᵢ θᵢ e^{(κ+j)θᵢ}`` (both zero for a ZVD-like
    command).

    Examples
    --------
    >>> import math
    >>> from qcontrol.synth.saccade.robust import zvd_equations
    >>> k = 0.0  # undamped: continuous ZVD is 1, 2, 1 at 0, π, 2π
    >>> [round(float(abs(v)), 12) for v in zvd_equations(k, [1, 2, 1], [0, math.pi, 2 * math.pi])]
    [0.0, 0.0, 0.0, 0.0]
    """
    a = np.asarray(pattern, dtype=float)
    th = np.asarray(angles, dtype=float)
    z = a * np.exp((kappa + 1j) * th)
    r0 = z.sum()  # eqs 62-63
    r1 = (th * z).sum()  # derivative with respect to ωn (and ζ)
    return np.array([r0.real, r0.imag, r1.real, r1.imag])


def _gaps(y: np.ndarray, delta: float, span: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounded gaps ``δ + span·sin²y`` (no overflow whatever the iterate) and ``dg/dy``."""
    return delta + span * np.sin(y) ** 2, span * np.sin(2 * y)


def _system(kappa: float, a: np.ndarray, y: np.ndarray, delta: float, span: float):
    """Residuals (…, 4) and Jacobians (…, 4, E−1) of :func:`zvd_equations` in ``y``."""
    s = kappa + 1j
    gaps, slope = _gaps(y, delta, span)
    th = np.concatenate((np.zeros(y.shape[:-1] + (1,)), np.cumsum(gaps, axis=-1)), axis=-1)
    e = a * np.exp(s * th)
    r0, r1 = e.sum(axis=-1), (th * e).sum(axis=-1)
    d0, d1 = s * e, e + th * s * e  # ∂R₀/∂θᵢ, ∂R₁/∂θᵢ
    # θᵢ depends on every earlier gap: ∂θᵢ/∂g_k = 1 for k < i
    c0 = np.cumsum(d0[..., ::-1], axis=-1)[..., ::-1][..., 1:]
    c1 = np.cumsum(d1[..., ::-1], axis=-1)[..., ::-1][..., 1:]
    value = np.stack((r0.real, r0.imag, r1.real, r1.imag), axis=-1)
    jac = np.stack((c0.real, c0.imag, c1.real, c1.imag), axis=-2) * slope[..., None, :]
    return value, jac, th


def _newton(kappa: float, a: np.ndarray, y: np.ndarray, delta: float, span: float,
            iterations: int = 40) -> np.ndarray:
    """Damped Gauss–Newton on every (pattern, start) row at once (a screening pass).

    Rows that converge are polished afterwards with :func:`scipy.optimize.root`; this
    pass only has to bring them into its basin, so a fixed iteration count is used.
    """
    damping = np.full(y.shape[0], 1e-3)
    value, jac, _ = _system(kappa, a, y, delta, span)
    cost = np.sum(value**2, axis=-1)
    eye = np.eye(y.shape[-1])
    for _ in range(iterations):
        jt = np.swapaxes(jac, -1, -2)
        normal = jt @ jac
        # Levenberg-Marquardt damping relative to the scale of JᵀJ, so the system stays
        # regular however large e^{κθ} makes the entries (heavily damped plants)
        scale = np.trace(normal, axis1=-2, axis2=-1) / y.shape[-1] + np.finfo(float).tiny
        lhs = normal + (damping * scale)[:, None, None] * eye
        step = np.linalg.solve(lhs, -(jt @ value[..., None]))[..., 0]
        trial = y + step
        t_value, t_jac, _ = _system(kappa, a, trial, delta, span)
        t_cost = np.sum(t_value**2, axis=-1)
        better = t_cost < cost
        y = np.where(better[:, None], trial, y)
        value = np.where(better[:, None], t_value, value)
        jac = np.where(better[:, None, None], t_jac, jac)
        cost = np.where(better, t_cost, cost)
        damping = np.where(better, damping * 0.3, damping * 10.0).clip(1e-12, 1e12)
    return y


def _polish(kappa: float, pattern: tuple[int, ...], y0: np.ndarray, limits: SearchLimits,
            span: float) -> Candidate | None:
    a = np.asarray(pattern, dtype=float)
    delta = limits.min_interval

    def equations(y: np.ndarray):
        value, jac, _ = _system(kappa, a, y, delta, span)
        return value, jac

    sol = root(equations, y0, jac=True, method="hybr", options={"xtol": 1e-14})
    value, _, th = _system(kappa, a, sol.x, delta, span)
    gaps = np.diff(th)
    scale = float(np.sum(np.abs(a) * np.exp(kappa * th)) * (1 + th[-1]))
    if not np.all(np.abs(value) <= 1e-11 * scale):
        return None
    if th[-1] > limits.horizon or np.min(gaps) < max(delta, 1e-6):
        return None
    return Candidate(pattern, tuple(float(x) for x in th), "zvd 5 events")


def _solve_all(osc: Oscillator, patterns: list[tuple[int, ...]], unit: np.ndarray,
               limits: SearchLimits, rank) -> Candidate | None:
    """Best ZVD candidate over ``patterns`` (every pattern from every start)."""
    if not patterns:
        return None
    delta = limits.min_interval
    span = (limits.horizon - delta * (_EVENTS - 1)) / (_EVENTS - 1)
    a = np.repeat(np.asarray(patterns, dtype=float), unit.shape[0], axis=0)
    y0 = np.tile(np.arcsin(np.sqrt(unit)), (len(patterns), 1))
    y = _newton(osc.kappa, a, y0, delta, span)
    value, _, th = _system(osc.kappa, a, y, delta, span)
    scale = np.sum(np.abs(a) * np.exp(osc.kappa * th), axis=-1) * (1 + th[:, -1])
    near = np.flatnonzero(np.max(np.abs(value), axis=-1) <= 1e-6 * scale)
    order = sorted(near.tolist(), key=lambda r: (rank(patterns[r // unit.shape[0]], th[r, -1]), r))
    best: Candidate | None = None
    for r in order:
        pattern = patterns[r // unit.shape[0]]
        if best is not None and rank(pattern, th[r, -1] - 1e-6) > rank(best.pattern, best.end):
            break
        candidate = _polish(osc.kappa, pattern, y[r], limits, span)
        if candidate is not None and (best is None or rank(candidate.pattern, candidate.end)
                                      < rank(best.pattern, best.end)):
            best = candidate
    return best


def bang_bang_patterns(move: int, lower: int, upper: int, events: int = _EVENTS
                       ) -> list[tuple[int, ...]]:
    """``events``-event patterns holding the level bounds alternately, then the target.

    Levels (relative to the start) ``hi, lo, hi, …`` or ``lo, hi, lo, …`` for
    ``events − 1`` arcs, then ``move``; patterns with a zero step are left out.

    Examples
    --------
    >>> from qcontrol.synth.saccade.robust import bang_bang_patterns
    >>> bang_bang_patterns(4, 0, 16)
    [(16, -16, 16, -16, 4)]
    >>> bang_bang_patterns(4, -16, 16)
    [(16, -32, 32, -32, 20), (-16, 32, -32, 32, -12)]
    """
    found = []
    for first, other in ((upper, lower), (lower, upper)):
        levels = (0,) + tuple(first if i % 2 == 0 else other for i in range(events - 1)) + (move,)
        pattern = tuple(b - a for a, b in zip(levels, levels[1:], strict=False))
        if 0 not in pattern and pattern not in found:
            found.append(pattern)
    return found


def _failure(request: SaccadeRequest, limits: SearchLimits, examined: int, window: float
             ) -> str:
    """Why no robust command was found, and what would actually help."""
    move = request.move
    widest = limits.upper - limits.lower if limits.cap is None else limits.cap
    feasible = [s for s in range(_EVENTS, _EVENTS * widest + 1)
                if next(amplitude_patterns(move, s, _EVENTS, limits.lower, limits.upper,
                                           limits.cap), None) is not None]
    where = (f"{request.start_level} -> {request.target_level} with levels in "
             f"[{request.bounds[0]}, {request.bounds[1]}]"
             + ("" if limits.cap is None else
                f" and at most max_units_per_instant={limits.cap} units per switch"))
    if not feasible:
        if limits.cap == 1 and move % 2 == 0:
            advice = (f" (five events of ±1 unit always sum to an odd number, the move is "
                      f"{move}); set max_units_per_instant to 2 or more, or use robust='none'")
        else:
            advice = "; raise max_units_per_instant or widen levels, or use robust='none'"
        return (f"the robust (ZVD-like) design uses exactly {_EVENTS} events, and no "
                f"{_EVENTS}-event integer pattern makes the move {where}{advice}")
    if feasible[0] > limits.max_switches:
        return (f"no {_EVENTS}-event integer pattern makes the move {where} with at most "
                f"max_switches={limits.max_switches} toggles (the fewest is {feasible[0]}); "
                f"raise max_switches to at least {feasible[0]}")
    return (f"none of the {examined} {_EVENTS}-event integer patterns examined ({where}, at "
            f"most {limits.max_switches} toggles) has a ZVD-like solution within "
            f"{window:.1f} ms; raise horizon_s or max_switches")


def _price(request: SaccadeRequest, draft: Draft, strategy: Strategy) -> dict:
    """Switches, duration and ±10 % robustness of ``draft`` against the nominal design of
    the same request (every option kept, ``robust="none"``)."""
    timeline = Timeline(times=np.asarray(draft.times), deltas=list(draft.pattern),
                        initial_level=request.start_level, min_level=request.bounds[0],
                        max_level=request.bounds[1])
    same = request.with_options(robust="none")
    nominal = finish(same, strategy(same))
    price = {"max_residual_pm10_pct_of_move": 100 * max_residual(request.plant, timeline,
                                                                 band=0.1),
             "nominal_switches": None, "nominal_last_switch_ms": None,
             "nominal_max_residual_pm10_pct_of_move": None}
    if nominal.success:
        price.update(nominal_switches=nominal.timeline.n_switches,
                     nominal_last_switch_ms=1e3 * nominal.timeline.end_time,
                     nominal_max_residual_pm10_pct_of_move=100 * max_residual(
                         request.plant, nominal.timeline, band=0.1))
    return price


def design_zvd(request: SaccadeRequest, strategy: Strategy) -> Draft | SaccadeDesign:
    """Robust (ZVD-like) saccade for a validated request; reports the price paid.

    ``strategy`` designs the non-robust command of a request (:func:`.nominal.nominal`).
    The price is measured against the non-robust design of the same request: extra
    switches and extra duration, and the largest residual over ±10 % frequency error
    (percent of the move) for both (``extra["robustness"]``).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.nominal import nominal
    >>> from qcontrol.synth.saccade.request import SaccadeRequest
    >>> from qcontrol.synth.saccade.robust import design_zvd
    >>> d = design_zvd(SaccadeRequest.build(qc.Plant.thesis(), 0, 4, robust="zvd"), nominal)
    >>> sum(map(abs, d.pattern)), d.extra["robustness"]["max_residual_pm10_pct_of_move"] < 5
    (6, True)
    """
    osc = request.oscillator
    move = request.move
    limits = request.limits(horizon_periods=2.0)
    unit = qmc.Sobol(d=_EVENTS - 1, scramble=False).random_base2(int(math.log2(_STARTS)))
    unit = 0.02 + 0.96 * unit  # starting gaps as fractions of the span (Sobol, fixed)

    def rank(pattern: tuple[int, ...], end: float) -> tuple[float, float]:
        switches = float(sum(abs(x) for x in pattern))
        return (switches, end) if request.objective == "min_switches" else (end, switches)

    def better(found: Candidate | None, best: Candidate | None) -> Candidate | None:
        if found is not None and (best is None or rank(found.pattern, found.end)
                                  < rank(best.pattern, best.end)):
            return found
        return best

    best: Candidate | None = None
    bang = []
    if request.objective == "min_time":
        cap = limits.cap
        bang = [p for p in bang_bang_patterns(move, limits.lower, limits.upper)
                if (cap is None or max(map(abs, p)) <= cap)
                and sum(map(abs, p)) <= limits.max_switches]
        best = better(_solve_all(osc, bang, unit, limits, rank), best)
    examined = 0
    truncated = False
    reached = 0
    first = abs(move) if abs(move) >= _EVENTS else abs(move) + 2 * math.ceil(
        (_EVENTS - abs(move)) / 2)
    for switches in range(first, limits.max_switches + 1, 2):
        patterns = [p for p in amplitude_patterns(move, switches, _EVENTS, limits.lower,
                                                  limits.upper, limits.cap) if p not in bang]
        if examined + len(patterns) > _MAX_PATTERNS:
            patterns = patterns[:_MAX_PATTERNS - examined]
            truncated = True
        examined += len(patterns)
        reached = switches
        best = better(_solve_all(osc, patterns, unit, limits, rank), best)
        if truncated or (best is not None and request.objective == "min_switches"):
            break
    search = request.search_summary(limits)
    search.update(events=_EVENTS, patterns_examined=examined + len(bang),
                  bang_bang_patterns=[list(p) for p in bang], starts_per_pattern=_STARTS,
                  truncated=truncated)
    window = 1e3 * float(osc.time(limits.horizon))
    if best is None:
        return SaccadeDesign.failed(_failure(request, limits, examined + len(bang), window),
                                    search)
    bounds = f"levels in [{request.bounds[0]}, {request.bounds[1]}]"
    if truncated:
        scope = (f"the {_EVENTS}-event integer patterns with {bounds} in order of toggles up "
                 f"to {reached} of the {limits.max_switches} toggles allowed")
    elif request.objective == "min_switches":
        scope = (f"every {_EVENTS}-event integer pattern with {bounds} and at most {reached} "
                 "toggles (the first count with a solution)")
    else:
        scope = (f"every {_EVENTS}-event integer pattern with {bounds} and at most "
                 f"{limits.max_switches} toggles")
    certificate = (
        f"best found: {scope} ({examined} examined"
        + (f", stopped at the budget of {_MAX_PATTERNS} patterns" if truncated else "") + ")"
        + (f", plus the bang-bang pattern{'s' if len(bang) > 1 else ''} alternating between "
           f"the level bounds ({', '.join(str(list(p)) for p in bang)})" if bang else "")
        + f", solved for zero residual and zero d(residual)/d(omega_n) from {_STARTS} fixed "
        f"starting points within {window:.1f} ms; patterns with other event counts not searched"
    )
    draft = Draft.of(request, best, optimality="best_found", certificate=certificate,
                     search=search)
    return Draft(draft.times, draft.pattern, draft.optimality, draft.certificate, draft.search,
                 {**dict(draft.extra), "robustness": _price(request, draft, strategy)})
