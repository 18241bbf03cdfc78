"""Pursuit synthesis speed: time per primitive and per whole command (medians).

Run: ``python benchmarks/bench_pursuit.py [--repeats N]``

Peers, run side by side in this process:

* a *naive Algorithm 1* that finds every OFF instant with the same bracketing root finder
  but evaluates eq 59 by re-simulating the whole command so far with the foundation's
  exact :class:`qcontrol.Response` (no carried equivalent impulse, eqs 49-58);
* the PWM baselines (open loop and LQR at 1 kHz) and the jointly optimised timings.

Real-time budget for comparison: one primitive lasts ``duration / pulses`` (17-28 ms on
the Table 13 profiles).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.optimize import brentq

import qcontrol as qc
from qcontrol.profiles import Profile
from qcontrol.synth.pursuit import make_task, track
from qcontrol.synth.pursuit.targets import desired_motion, on_grid

P3 = qc.Plant.thesis(order=3)
P2 = P3.second_order_part()
TABLE13 = [("ramp", 0.5, 18), ("half_triangle", 0.36, 20), ("half_sine", 0.407, 20),
           ("abs_sine", 0.35, 20)]


class _Steps:
    def __init__(self, times, deltas):
        self.times, self.deltas, self.initial_level = np.asarray(times), np.asarray(deltas), 0


def naive_algorithm1(desired, t_on, t_target):
    """Algorithm 1 with eq 59 replaced by a full re-simulation per evaluation."""
    times: list[float] = []
    deltas: list[float] = []
    polarity, reference = 1, 0
    for start, end in zip(t_on.tolist(), t_target.tolist(), strict=True):
        target = float(desired(end))
        if (reference == 0 and target > 0.5) or (reference == 1 and target < 0.5):
            polarity, reference = -polarity, 1 - reference
            pre, off = ([], []), -polarity
        else:
            pre, off = ([start], [polarity]), -polarity

        def miss(t_off, pre=pre, off=off, end=end, target=target, done=(tuple(times),
                                                                          tuple(deltas))):
            command = _Steps([*done[0], *pre[0], t_off], [*done[1], *pre[1], off])
            return float(qc.Response(P2, command).levels(end)) - target

        low, high = miss(start), miss(end)
        t_off = start if abs(low) < 1e-13 else end if abs(high) < 1e-13 else brentq(
            miss, start, end, xtol=1e-14)
        times += pre[0] + [t_off]
        deltas += pre[1] + [off]
    return times, deltas


def median_seconds(function, repeats: int) -> float:
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        samples.append(time.perf_counter() - started)
    return statistics.median(samples)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args(argv)
    n = args.repeats
    print(f"medians over {n} runs (slow peers over {max(n // 10, 3)})\n")
    header = (f"{'profile':<15}{'prim':>5}{'per prim us':>13}{'track ms':>10}{'naive ms':>10}"
              f"{'ratio':>7}{'pursuit+tail ms':>17}{'rms ms':>9}{'pwm ms':>8}{'lqr ms':>8}"
              f"{'budget/prim ms':>16}")
    print(header)
    print("-" * len(header))
    for shape, duration, pulses in TABLE13:
        profile = Profile.named(shape, duration=duration)
        task = make_task(P3, profile, pulses=pulses)
        desired = desired_motion(P3, task, lag_compensation=True)
        t_on, t_target = on_grid(duration, pulses)
        ours = median_seconds(lambda: track(P2, desired, t_on, t_target), n)  # noqa: B023
        slow = max(n // 10, 3)
        naive = median_seconds(lambda: naive_algorithm1(desired, t_on, t_target), slow)  # noqa: B023
        full = median_seconds(lambda: qc.pursuit(P3, profile, pulses=pulses), n)  # noqa: B023
        rms = median_seconds(
            lambda: qc.pursuit(P3, profile, pulses=pulses, objective="rms"), slow)  # noqa: B023
        pwm = median_seconds(lambda: qc.pwm_open_loop(P3, profile, pulses=pulses), n)  # noqa: B023
        lqr = median_seconds(lambda: qc.pwm_lqr(P3, profile), slow)  # noqa: B023
        ref_times, _ = naive_algorithm1(desired, t_on, t_target)
        mine = track(P2, desired, t_on, t_target)
        assert np.allclose(np.sort(ref_times), np.sort(mine.steps()[0]), atol=1e-9)
        print(f"{shape:<15}{pulses:>5}{ours / pulses * 1e6:>13.1f}{ours * 1e3:>10.3f}"
              f"{naive * 1e3:>10.3f}{naive / ours:>7.1f}{full * 1e3:>17.3f}{rms * 1e3:>9.1f}"
              f"{pwm * 1e3:>8.3f}{lqr * 1e3:>8.1f}{duration / pulses * 1e3:>16.1f}")
    print("\nratio = naive re-simulating Algorithm 1 / carried equivalent impulse (same result)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
