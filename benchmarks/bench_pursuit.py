"""Pursuit synthesis speed: time per primitive and per whole command (medians).

Run: ``python benchmarks/bench_pursuit.py [--repeats N]``
(``--lqr-weights`` prints the PWM-LQR weight sweep of docs/pursuit.md instead).

Per primitive: the median over runs of a whole ``track`` divided by ``m`` (the average),
and the *worst primitive latency*: each primitive timed on its own (one ``next()`` of
:func:`qcontrol.synth.pursuit.iter_track`), the median over runs taken per primitive,
then the maximum over the primitives.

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
from qcontrol.synth import get_method
from qcontrol.synth.pursuit import iter_track, make_task, track
from qcontrol.synth.pursuit.targets import desired_motion, on_grid
from qcontrol.synth.pwm import DEFAULT_WEIGHT_POSITION, WEIGHT_GRID, lqr_weight_sweep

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


def primitive_latencies(desired, t_on, t_target, repeats: int) -> np.ndarray:
    """Median (over runs) time of every single primitive, in seconds."""
    runs = []
    for _ in range(repeats):
        steps = iter_track(P2, desired, t_on, t_target)
        times = []
        while True:
            started = time.perf_counter()
            try:
                next(steps)
            except StopIteration:
                break
            times.append(time.perf_counter() - started)
        runs.append(times)
    return np.median(np.asarray(runs), axis=0)


def weight_sweep() -> int:
    """The PWM-LQR weight sweep (RMS deg / switches) behind the documented default."""
    root = __import__("pathlib").Path(__file__).resolve().parent.parent / "scenarios"
    rows = []
    for name in ("table13_test1", "table13_test2", "table13_test3", "table13_test4",
                 "fig73_slow_ramp"):
        scenario = qc.load_scenario(root / f"{name}.yaml")
        task = scenario.cases[0][1]
        sweep = lqr_weight_sweep(scenario.plant, task)
        ours = get_method("pursuit")(scenario.plant, task).n_switches
        rows.append((name, sweep, ours))
    print("PWM-LQR weight_position sweep (R = 1): RMS error [deg] / switches; "
          "Algorithm 1's switches in the last column\n")
    print(f"{'scenario':<17}" + "".join(f"{w:>14g}" for w in WEIGHT_GRID) + f"{'Alg. 1':>8}")
    for name, sweep, ours in rows:
        cells = "".join(f"{r:>8.4f} /{n:>4d}" for r, n in zip(sweep.rms_deg, sweep.switches,
                                                                  strict=True))
        print(f"{name:<17}{cells}{ours:>8d}")
    mean = np.mean([sweep.rms_deg for name, sweep, _ in rows if name.startswith("table13")],
                   axis=0)
    print(f"{'mean Table 13':<17}" + "".join(f"{r:>14.4f}" for r in mean))
    best = WEIGHT_GRID[int(np.argmin(mean))]
    print(f"\nrule: smallest mean Table 13 RMS -> weight_position = {best:g} "
          f"(DEFAULT_WEIGHT_POSITION = {DEFAULT_WEIGHT_POSITION:g})")
    return 0 if best == DEFAULT_WEIGHT_POSITION else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--lqr-weights", action="store_true",
                        help="print the PWM-LQR weight sweep instead of timing")
    args = parser.parse_args(argv)
    if args.lqr_weights:
        return weight_sweep()
    n = args.repeats
    slow = max(n // 5, 7)
    print(f"medians over {n} runs (slow peers: naive, rms, lqr over {slow})\n")
    header = (f"{'profile':<15}{'prim':>5}{'avg/prim us':>13}{'worst prim us':>15}"
              f"{'track ms':>10}{'naive ms':>10}{'ratio':>7}{'pursuit+tail ms':>17}"
              f"{'rms ms':>9}{'pwm ms':>8}{'lqr ms':>8}{'budget/prim ms':>16}")
    print(header)
    print("-" * len(header))
    for shape, duration, pulses in TABLE13:
        profile = Profile.named(shape, duration=duration)
        task = make_task(P3, profile, pulses=pulses)
        desired = desired_motion(P3, task, lag_compensation=True)
        t_on, t_target = on_grid(duration, pulses)
        ours = median_seconds(lambda: track(P2, desired, t_on, t_target), n)  # noqa: B023
        worst = float(np.max(primitive_latencies(desired, t_on, t_target, n)))
        naive = median_seconds(lambda: naive_algorithm1(desired, t_on, t_target), slow)  # noqa: B023
        full = median_seconds(lambda: qc.pursuit(P3, profile, pulses=pulses), n)  # noqa: B023
        rms = median_seconds(
            lambda: qc.pursuit(P3, profile, pulses=pulses, objective="rms"), slow)  # noqa: B023
        pwm = median_seconds(lambda: qc.pwm_open_loop(P3, profile, pulses=pulses), n)  # noqa: B023
        lqr = median_seconds(lambda: qc.pwm_lqr(P3, profile), slow)  # noqa: B023
        ref_times, _ = naive_algorithm1(desired, t_on, t_target)
        mine = track(P2, desired, t_on, t_target)
        assert np.allclose(np.sort(ref_times), np.sort(mine.steps()[0]), atol=1e-9)
        print(f"{shape:<15}{pulses:>5}{ours / pulses * 1e6:>13.1f}{worst * 1e6:>15.1f}"
              f"{ours * 1e3:>10.3f}{naive * 1e3:>10.3f}{naive / ours:>7.1f}{full * 1e3:>17.3f}"
              f"{rms * 1e3:>9.1f}{pwm * 1e3:>8.3f}{lqr * 1e3:>8.1f}"
              f"{duration / pulses * 1e3:>16.1f}")
    print("\nratio = naive re-simulating Algorithm 1 / carried equivalent impulse (same result)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


def _side_by_side(ours, peer, repeats: int) -> tuple[float, float]:
    """Medians of ``ours`` and ``peer`` run in turn, round after round (a load burst on a
    shared machine hits both alike, so the ratio stays fair)."""
    ours(), peer()  # warm-up
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for function, bucket in zip((ours, peer), times, strict=True):
            start = time.perf_counter()
            function()
            bucket.append(time.perf_counter() - start)
    return statistics.median(times[0]), statistics.median(times[1])


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    out = []
    for shape, duration, pulses in TABLE13[:1] if quick else TABLE13:
        profile = Profile.named(shape, duration=duration)
        task = make_task(P3, profile, pulses=pulses)
        desired = desired_motion(P3, task, lag_compensation=True)
        t_on, t_target = on_grid(duration, pulses)
        repeats = 3 if quick else 15
        ours, peer = _side_by_side(lambda: track(P2, desired, t_on, t_target),  # noqa: B023
                                   lambda: naive_algorithm1(desired, t_on, t_target), repeats)  # noqa: B023
        out.append((f"Algorithm 1, {shape}, {pulses} pulses", ours, peer,
                    "Algorithm 1 re-simulating eq 59 per evaluation (same switch times)"))
    return out
