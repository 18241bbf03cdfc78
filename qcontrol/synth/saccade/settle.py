"""Settle-optimal saccades on the full model: MSDSVS's pattern, instants by IPOPT.

MSDSVS nulls the oscillatory mode only (eqs 62–63); on the third-order model (eqs 40–41)
the lag mode ``e^{−t/τ}`` is left as a creep that the 2 % settling time includes, so a
command that is exact on the oscillator settles later than it could.  Here the switch
*pattern* of the MSDSVS seed (:func:`~.design.design_saccade`, any of its options) is
kept — so the running levels, and with them the level bounds (eq 47 or the actuator
range), are those of the seed — and its instants are moved to minimise the 2 % settling
time on the *evaluation* model (all modes, e.g. the full third-order plant):

* decision variables: the instants ``t₂ … tₙ`` (``t₁ = 0``) and the settling time ``T``;
* objective: ``min T``;
* constraints: ``|y(τⱼ) − p1| ≤ b`` on ``samples`` instants ``τⱼ`` spread from ``T`` to one
  damped period after the last switch (the closed form of :mod:`qcontrol.simulate` written
  symbolically, :func:`qcontrol.synth.nlp.level_expression`), and at that end the envelope
  of the free response ``|c_osc w_osc| e^{−σ H} + |c_lag w_lag| e^{−H/τ} ≤ b`` (so the
  response never leaves the band afterwards: every term only decays); ``tᵢ₊₁ − tᵢ ≥
  min_interval_s``.  The band is tightened by :data:`BAND_MARGIN` so that the peaks the
  optimum places *on* the band between two samples stay inside it.

IPOPT (exact Jacobian and Hessian from CasADi) starts from the seed with ``T`` its exact
settling time.  The result is a local optimum (KKT point) of that smooth problem; the
command returned is checked afterwards with the exact, dense
:func:`qcontrol.metrics.settling_time` on the evaluation model, and the seed is returned
unchanged if it were not improved.  CasADi is imported lazily (:mod:`qcontrol.synth.nlp`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qcontrol.metrics import settling_time
from qcontrol.plant import Plant, require_plant
from qcontrol.simulate import residual
from qcontrol.synth.nlp import level_expression, modal_state_expression, solve_nlp
from qcontrol.synth.options import takes_options
from qcontrol.synth.saccade.design import design_saccade
from qcontrol.synth.saccade.options import SettleOptions
from qcontrol.timeline import Exposure, Timeline

__all__ = ["BAND_MARGIN", "SettleDesign", "design_settle_saccade", "instant_floor"]

#: relative tightening of the band in the optimisation (peaks between samples stay inside)
BAND_MARGIN = 2e-3


@dataclass(frozen=True)
class SettleDesign:
    """Outcome of :func:`design_settle_saccade`.

    Attributes
    ----------
    timeline : Timeline
        The optimised command (the seed's pattern, merged where two instants met).
    seed : Timeline
        The MSDSVS command whose pattern was kept.
    evaluation_plant : Plant
        The linear model the settling time was minimised on (``for_command`` applied).
    settling_time, seed_settling_time : float
        Exact 2 % (``band``) settling times on ``evaluation_plant``, seconds from the first
        switch (:func:`qcontrol.metrics.settling_time`).
    status : str
        IPOPT's return status; ``iterations`` its iteration count.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.settle import SettleDesign
    >>> tl = qc.saccade(qc.Plant.thesis(), 0, 4)
    >>> round(SettleDesign(tl, tl, qc.Plant.thesis(), 0.035, 0.039, "Solve_Succeeded", 9).gain, 6)
    0.004
    """

    timeline: Timeline
    seed: Timeline
    evaluation_plant: Plant
    settling_time: float
    seed_settling_time: float
    status: str
    iterations: int

    @property
    def gain(self) -> float:
        """Settling time saved against the seed, seconds."""
        return self.seed_settling_time - self.settling_time


def instant_floor(options: SettleOptions) -> float:
    """Smallest gap between consecutive instants the optimiser may use (seconds).

    ``min_interval_s``; with a cap on units per instant and no interval the switches may
    not merge either, so they stay the seed search's near-merge spacing apart.

    Examples
    --------
    >>> from qcontrol.synth.saccade.options import SettleOptions
    >>> from qcontrol.synth.saccade.settle import instant_floor
    >>> instant_floor(SettleOptions()), instant_floor(SettleOptions(max_units_per_instant=2))
    (0.0, 0.0001)
    """
    from qcontrol.synth.saccade.request import MERGE_SPACING_S

    if options.max_units_per_instant is not None:
        return max(options.min_interval_s, MERGE_SPACING_S)
    return options.min_interval_s


@takes_options(SettleOptions)
def design_settle_saccade(
    plant: Plant,
    start_level: int,
    target_level: int,
    *,
    evaluation_plant: Plant | None = None,
    exposures: Sequence[Exposure] = (),
    options: SettleOptions,
) -> SettleDesign:
    """Saccade with the fewest-settling instants for MSDSVS's switch pattern.

    Parameters
    ----------
    plant : Plant
        Model the MSDSVS seed is designed on (its oscillatory mode, as
        :func:`qcontrol.saccade`).
    start_level, target_level : int
        ``p0`` and ``p1``.
    evaluation_plant : Plant, optional
        Model the settling time is minimised on, all modes (default ``plant``: a
        third-order plant is then both the seed's and the optimisation's model).
    exposures : sequence of Exposure
        Camera frames carried by the Timeline.
    band, samples, and every option of :func:`qcontrol.design_saccade`
        Declared by :class:`~qcontrol.synth.saccade.options.SettleOptions`.

    Returns
    -------
    SettleDesign

    Raises
    ------
    ValueError
        When the seed cannot be designed (its message), and
        :class:`~qcontrol.synth.nlp.SolverError` (a ``ValueError``) naming the move and
        IPOPT's status when the solver stops without an optimum.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.settle import design_settle_saccade
    >>> d = design_settle_saccade(qc.Plant.thesis(order=3), 0, 4)
    >>> d.timeline.deltas.tolist(), round(d.seed_settling_time * 1e3, 2), round(d.settling_time * 1e3, 2)
    ([2, 1, 1], 57.19, 51.62)
    """
    import casadi as ca

    if options.tick_s is not None:
        raise ValueError(f"tick_s={options.tick_s!r} cannot be combined with the settle-optimal "
                         "saccade: its optimised instants are continuous (round them with "
                         "qcontrol export, or use msdsvs with tick_s)")
    if start_level == target_level:
        raise ValueError(f"settle-optimal saccade: start_level == target_level == {start_level}; "
                         "a settling time needs a move")
    design = design_saccade(plant, start_level, target_level, exposures=exposures,
                            options=options.seed_options())
    if not design.success:
        raise ValueError(f"settle-optimal saccade {start_level}->{target_level}: the MSDSVS "
                         f"seed failed: {design.message}")
    seed = design.timeline
    model = require_plant(evaluation_plant if evaluation_plant is not None else plant,
                          "evaluation_plant").for_command(seed)  # the plant-per-move rule
    if model.level_angles_deg is not None:
        raise ValueError("settle-optimal saccade: the evaluation plant has a level-angle table; "
                         "the band constraint assumes the linear map Θ = Ψ p (eq 36)")
    seed_settle = settling_time(model, seed, options.band)
    n = seed.times.size
    if n < 2:  # a single switch has nothing to move
        return SettleDesign(seed, seed, model, seed_settle, seed_settle, "not_needed", 0)
    deltas = seed.deltas.astype(float)
    move = float(target_level - start_level)
    band = options.band * abs(move) * (1.0 - BAND_MARGIN)  # levels (a linear angle map: Ψ p)
    horizon = 2.0 * math.pi / model.damped_frequency  # one damped period after the last switch

    # decision variables: instants (t₁ = 0 held by its bounds) and the settling time
    t = ca.SX.sym("t", n)
    settle = ca.SX.sym("T")
    end = t[n - 1] + horizon
    fraction = np.linspace(0.0, 1.0, options.samples)
    samples = settle + (end - settle) * fraction
    # constraints: inside the band from T on (eqs 6 / 41 / 43 at the samples) ...
    deviation = level_expression(model, deltas, t, samples, float(start_level)) - target_level
    # ... and the free-response envelope at the end, after which every mode only decays
    envelope = 0
    for mode in model.modes():
        re, im = modal_state_expression(mode.pole, deltas, t, t[n - 1])
        c = mode.coefficient
        zr, zi = c.real * re - c.imag * im, c.real * im + c.imag * re
        envelope = envelope + ca.sqrt(zr**2 + zi**2 + 1e-30) * math.exp(mode.pole.real * horizon)
    gaps = t[1:] - t[:-1]
    constraints = ca.vertcat(deviation, envelope, gaps, end - settle)
    floor = instant_floor(options)
    m = options.samples
    lbg = np.concatenate([np.full(m, -band), [-np.inf], np.full(n - 1, floor), [0.0]])
    ubg = np.concatenate([np.full(m, band), [band], np.full(n - 1, np.inf), [np.inf]])
    lbx = np.zeros(n + 1)
    ubx = np.concatenate([[0.0], np.full(n, np.inf)])
    x0 = np.concatenate([seed.times, [min(seed_settle, seed.end_time + horizon)]])
    task = (f"settle-optimal saccade {start_level}->{target_level} "
            f"(pattern {seed.deltas.tolist()}, {model.describe()})")
    solution = solve_nlp(task, ca.vertcat(t, settle), settle, constraints, x0=x0, lbx=lbx,
                         ubx=ubx, lbg=lbg, ubg=ubg)
    times = np.maximum.accumulate(np.clip(solution.x[:n], 0.0, None))
    times = _snap(times, floor)
    timeline = Timeline.from_steps(times, seed.deltas, initial_level=seed.initial_level,
                                   min_level=seed.min_level, max_level=seed.max_level,
                                   exposures=tuple(exposures), plant=seed.plant)
    settled = settling_time(model, timeline, options.band)
    if not settled < seed_settle:  # never return a command that settles later than the seed
        return SettleDesign(seed, seed, model, seed_settle, seed_settle, solution.status,
                            solution.iterations)
    check = residual(model, timeline)
    meta = dict(seed.meta)
    meta.update(
        method="settle_optimal", objective=f"min {100 * options.band:g} % settling time",
        evaluation_model=model.describe(), seed_pattern=seed.deltas.tolist(),
        seed_settling_ms=1e3 * seed_settle, settling_ms=1e3 * settled,
        switches=timeline.n_switches, last_switch_ms=1e3 * timeline.end_time,
        residual_levels=check.amplitude, lag_residual_levels=check.lag_amplitude,
        optimality="local (KKT point of the sampled problem, IPOPT)",
        certificate=(f"IPOPT {solution.status} after {solution.iterations} iterations on "
                     f"{m} band samples (band tightened by {BAND_MARGIN:g}); settling checked "
                     "exactly on the evaluation model"),
        solver="casadi/ipopt")
    return SettleDesign(timeline.replace(meta=meta), seed, model, settled, seed_settle,
                        solution.status, solution.iterations)


def _snap(times: np.ndarray, floor: float) -> np.ndarray:
    """Instants closer than 1 ns merge (allowed only without a floor); gaps the solver left
    a hair under ``floor`` (its bound tolerance) are restored to it."""
    out = times.copy()
    for i in range(1, out.size):
        gap = out[i] - out[i - 1]
        if floor == 0.0 and gap < 1e-9:
            out[i] = out[i - 1]
        elif gap < floor:
            out[i] = out[i - 1] + floor
    return out
