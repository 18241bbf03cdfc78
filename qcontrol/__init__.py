"""qcontrol — command design for quantized, compliant actuators.

Public API
----------
Models and commands
    :class:`Plant`            2nd / 3rd-order positioner model (eqs 5, 40), level bounds
    :class:`Timeline`         integer switching command, exposures, JSON (``qcontrol.timeline/1``)
    :class:`Exposure`         a camera exposure window
Simulation (exact, closed form)
    :func:`simulate`          angle in degrees at given times (eqs 6, 41, 43)
    :func:`velocity`          angular velocity in degrees/s
    :class:`Response`         reusable evaluator of one command on one plant
    :func:`residual`          residual vibration after the last switch (amplitude, phase)
Metrics
    :mod:`qcontrol.metrics`   settling time, overshoot, rise time, RMS error, switch counts
Synthesis
    :mod:`qcontrol.synth`     method registry used by scenarios and the CLI
    :func:`pursuit`           smooth pursuit in one level increment (Algorithm 1 + tail, §6.3)
    :func:`design_pursuit`    the same with the design's facts (:class:`PursuitDesign`)
    :func:`pwm_open_loop`     open-loop PWM baseline on the same pulse grid (Table 13)
    :func:`pwm_lqr`           LQR + PWM quantization baseline at 1 kHz (Fig 73)
    :func:`saccade`           MSDSVS saccade: zero residual vibration, min switches / min time (§3.1)
    :func:`design_saccade`    the same with the optimality certificate (:class:`SaccadeDesign`)
    :func:`sensitivity`       residual vibration vs frequency / damping error (Fig 12)
Scenarios
    :func:`load_scenario`, :func:`run_scenario`
Profiles
    :mod:`qcontrol.profiles`  desired pursuit motions (ramp, half sine, ...)

Examples
--------
>>> import qcontrol as qc
>>> plant = qc.Plant.thesis()
>>> step = qc.Timeline.step(0, 4)
>>> round(qc.metrics.overshoot(plant, step), 3)
0.544
"""

from qcontrol import metrics, profiles, scenario, synth
from qcontrol.plant import Plant
from qcontrol.scenario import Scenario, ScenarioResult, load_scenario, run_scenario
from qcontrol.simulate import Residual, Response, residual, simulate, velocity
from qcontrol.synth.pursuit import PursuitDesign, design_pursuit, pursuit
from qcontrol.synth.pwm import pwm_lqr, pwm_open_loop
from qcontrol.synth.saccade import SaccadeDesign, design_saccade, saccade
from qcontrol.synth.saccade.sensitivity import SensitivityCurve, sensitivity
from qcontrol.timeline import TIMELINE_FORMAT, Exposure, Timeline

__version__ = "0.1.0"

#: internals that were exported at the top before 0.2 (issue 8): where they live now
_MOVED = {"Command": "qcontrol.simulate", "Mode": "qcontrol.plant",
          "level_response": "qcontrol.simulate", "modal_states": "qcontrol.simulate"}


def __getattr__(name: str):
    """Deprecated top-level names: still found for one release, with a warning."""
    if name in _MOVED:
        import importlib
        import warnings

        warnings.warn(f"qcontrol.{name} is deprecated; import it from {_MOVED[name]}",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module 'qcontrol' has no attribute {name!r}")

__all__ = [
    "TIMELINE_FORMAT",
    "Exposure",
    "Plant",
    "PursuitDesign",
    "Residual",
    "Response",
    "SaccadeDesign",
    "Scenario",
    "ScenarioResult",
    "SensitivityCurve",
    "Timeline",
    "design_pursuit",
    "design_saccade",
    "load_scenario",
    "metrics",
    "profiles",
    "pursuit",
    "pwm_lqr",
    "pwm_open_loop",
    "residual",
    "run_scenario",
    "saccade",
    "scenario",
    "sensitivity",
    "simulate",
    "synth",
    "velocity",
]
