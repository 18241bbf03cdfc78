"""Plant identification from a measured response (§3.2.1, Fig 9; §3.2.2).

The thesis identified its model "by the observation of a step response" (Fig 9): 14.4 Hz,
ζ 0.19, and 16.1 Hz for a full-stroke step.  :func:`identify` does the same by nonlinear
least squares on samples ``(t, θ)`` of a measured response:

``min_x Σᵢ (θ_model(tᵢ; x) − θᵢ)²``  with  ``θ_model = qcontrol.simulate(plant(x), command(x), t) + θ₀``

so identification and simulation use one model (the exact closed form, eqs 6 / 41 / 43).
``x`` holds ``ωn`` (as ``fn``), ``ζ``, the degrees per level ``Ψ`` (eq 36), ``τ`` for the
third-order model (eq 40), the encoder's angle of level 0 ``θ₀``, and — for a bare step
without a timeline — the step's start time.  Confidence intervals come from the Jacobian
``J`` at the optimum: ``cov = s² (JᵀJ)⁻¹`` with ``s² = SSR / (n − p)`` and Student-t
quantiles with ``n − p`` degrees of freedom (the linearised, white-noise intervals).

* **One step, no timeline.** The start time and the size in degrees are found from the data;
  the size in levels is ``step_levels`` (default 1, so the gain is the step's height).  The
  initial guess: settled angles before and after, the crossings of the final value (the
  damped period), the overshoot and the logarithmic decrement of successive lobes (ζ).
* **Any switching command** (a :class:`~qcontrol.Timeline` whose instants are known): the
  guess is a grid over ``fn`` and ``ζ`` with ``Ψ`` and ``θ₀`` solved linearly at each node.
* **Several moves** (events separated by rests longer than ``move_gap_s``): each move is
  simulated on the plant its amplitude picks (:meth:`Plant.for_command`, §3.2.2) and the moves'
  level responses are superposed; the fit returns a :class:`~qcontrol.Plant` with a second
  natural frequency ``large_stroke_frequency_hz`` when moves of both classes were measured,
  and its level table ``level_angles_deg`` (Fig 71): the angle of every level the moves rest
  at is a fitted parameter, the levels in between are interpolated.
"""

from qcontrol.identification.fit import Identification, identify
from qcontrol.identification.moves import split_moves

__all__ = ["Identification", "identify", "split_moves"]
