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
Identification
    :func:`identify`          fit fn, zeta, deg/level (and tau) to a measured response (§3.2.1)
    :class:`Identification`   the fitted plant, intervals and residual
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

import importlib
import sys
import types

from qcontrol.version import __version__ as __version__

#: the public names and the module each comes from; imported on first use (PEP 562), so
#: ``import qcontrol`` (and so ``qcontrol --help`` / ``--version``) does not pay for
#: scipy, cvxpy, matplotlib or the synthesis registry until something needs them
_PUBLIC = {
    "Plant": "qcontrol.plant",
    "Identification": "qcontrol.identification", "identify": "qcontrol.identification",
    "Scenario": "qcontrol.scenario", "ScenarioResult": "qcontrol.scenario",
    "load_scenario": "qcontrol.scenario", "run_scenario": "qcontrol.scenario",
    "Residual": "qcontrol.simulate", "Response": "qcontrol.simulate",
    "residual": "qcontrol.simulate",
    "velocity": "qcontrol.simulate",
    "PursuitDesign": "qcontrol.synth.pursuit", "design_pursuit": "qcontrol.synth.pursuit",
    "pursuit": "qcontrol.synth.pursuit",
    "pwm_lqr": "qcontrol.synth.pwm", "pwm_open_loop": "qcontrol.synth.pwm",
    "SaccadeDesign": "qcontrol.synth.saccade", "design_saccade": "qcontrol.synth.saccade",
    "saccade": "qcontrol.synth.saccade",
    "SensitivityCurve": "qcontrol.synth.saccade.sensitivity",
    "sensitivity": "qcontrol.synth.saccade.sensitivity",
    "TIMELINE_FORMAT": "qcontrol.timeline", "Exposure": "qcontrol.timeline",
    "Timeline": "qcontrol.timeline",
}
_SUBMODULES = ("metrics", "profiles", "scenario", "synth")

#: internals that were exported at the top before 0.2 (issue 8): where they live now
_MOVED = {"Command": "qcontrol.simulate", "Mode": "qcontrol.plant",
          "level_response": "qcontrol.simulate", "modal_states": "qcontrol.simulate"}


def __getattr__(name: str):
    """Public names on first use; deprecated top-level names with a warning."""
    if name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value  # later look-ups are plain attribute reads
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"qcontrol.{name}")
    if name in _MOVED:
        import warnings

        warnings.warn(f"qcontrol.{name} is deprecated; import it from {_MOVED[name]}",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module 'qcontrol' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Face(types.ModuleType):
    """The package face: ``qcontrol.simulate`` is the function, although a submodule has the
    same name (the import system binds a loaded submodule on its parent; the face keeps the
    function, as the eager ``from qcontrol.simulate import simulate`` used to)."""

    @property
    def simulate(self):
        from qcontrol.simulate import simulate

        return simulate

    @simulate.setter
    def simulate(self, value) -> None:  # the submodule being bound: keep the function
        pass


sys.modules[__name__].__class__ = _Face

__all__ = [
    "TIMELINE_FORMAT",
    "Exposure",
    "Identification",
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
    "identify",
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
