"""Benchmark: saccade design time per move (median), for each objective and level mode.

Run: ``python benchmarks/bench_saccade.py [--repeats 5] [--zvd-repeats 3]``.  For every
move 0 -> N, N = 1..16, on the thesis plant, prints the median design time of
``qc.saccade`` per objective × level mode (the robust ZVD-like column with its own, smaller
repeat count), the median over the 16 moves, and the same for the peer run side by side in
the same process (also a median over ``--repeats`` runs), with a check that the peer's
answer agrees with ours:

* peer — the published MSDSVS recipe of Schultz & Ueda as the thesis describes it (§6.3.4):
  nested loops over amplitude patterns of 3 switch instants, and for each pattern a
  numerical solver (``scipy.optimize.root``) started from a grid of instants; the earliest
  converged solution of the fewest-switch patterns is kept.  Same objective, no
  certificate.  (Four-instant patterns are left out of the peer: it would only be slower.)
  ``agree`` says whether it found our switch count and our last switch time (to 1 µs).

The issue's target: ≤ 50 ms median per move for ``min_switches``.

``--tick SECONDS [--tolerance LEVELS] [--min-interval SECONDS]`` prints the tick-aware table
instead (docs/saccades.md):
for every move 0 -> N and both objectives (``min_switches`` bounded, ``min_time`` actuator),
the continuous design, its naive rounding to the tick (residual) and the tick-aware design
(switches, last switch, residual, optimality) with its median design time.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time

import numpy as np
from scipy.optimize import root

import qcontrol as qc
from qcontrol.synth.saccade import round_to_ticks

MODES = (("min_switches", "bounded"), ("min_switches", "actuator"), ("min_time", "bounded"),
         ("min_time", "actuator"), ("min_time", "pair"), ("min_switches", "bounded zvd"))


def median_seconds(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def peer_msdsvs(plant: qc.Plant, move: int) -> tuple[tuple[int, ...], float] | None:
    """Nested loops over 3-instant patterns + a numerical solver per pattern (bounded)."""
    plant = plant.for_move(0, move)
    s = plant.decay_rate + 1j * plant.damped_frequency
    horizon = 2 * np.pi / plant.damped_frequency
    starts = np.linspace(0.05, 0.95, 8) * horizon
    for switches in range(move, move + 7, 2):
        best = None
        for a1, a2 in itertools.product(range(-switches, switches + 1), repeat=2):
            pattern = (a1, a2, move - a1 - a2)
            levels = np.cumsum(pattern)
            if (0 in pattern or sum(map(abs, pattern)) != switches or levels.min() < 0
                    or levels.max() > move):
                continue
            for t2, t3 in itertools.combinations(starts, 2):
                def equations(x, pattern=pattern):
                    r = np.sum(np.asarray(pattern) * np.exp(s * np.array([0.0, x[0], x[1]])))
                    return [r.real, r.imag]
                sol = root(equations, [t2, t3], method="hybr")
                t = sol.x
                if sol.success and 0 < t[0] < t[1] <= horizon and (best is None or t[1] < best[1]):
                    best = (pattern, float(t[1]))
        if best is not None:
            return best
    return None


TICK_MODES = (("min_switches", "bounded"), ("min_time", "actuator"))


def tick_table(plant: qc.Plant, tick: float, tolerance: float, repeats: int,
               min_interval: float = 0.0) -> None:
    """Naive rounding against the tick-aware design, N = 1..16, with design times."""
    print(f"tick {tick:g} s, tolerance {tolerance:g} levels, minimum interval "
          f"{1e3 * min_interval:g} ms, thesis plant; design time: median of {repeats} run(s)")
    columns = ("objective", "N", "cont sw", "cont last ms", "naive residual", "aware sw",
               "aware last ms", "aware residual", "min gap ms", "optimality", "design ms")
    print("  ".join(f"{c:>14}" for c in columns))
    for objective, levels in TICK_MODES:
        times, failures = [], []
        for n in range(1, 17):
            options = {"objective": objective, "levels": levels, "min_interval_s": min_interval}
            continuous = qc.saccade(plant, 0, n, **options)
            naive = qc.residual(continuous.plant, round_to_ticks(continuous, tick)).amplitude
            seconds = median_seconds(lambda n=n, o=options: qc.design_saccade(
                plant, 0, n, tick_s=tick, tolerance=tolerance, **o), repeats)
            times.append(seconds)
            design = qc.design_saccade(plant, 0, n, tick_s=tick, tolerance=tolerance, **options)
            row = [objective, str(n), str(continuous.n_switches),
                   f"{1e3 * continuous.end_time:.2f}", f"{naive:.2e}"]
            if design.success:
                tl = design.timeline
                row += [str(tl.n_switches), f"{1e3 * tl.end_time:.2f}",
                        f"{qc.residual(tl.plant, tl).amplitude:.2e}",
                        f"{1e3 * float(np.min(np.diff(tl.times))):.3f}", design.optimality]
            else:
                failures.append(n)
                row += ["-", "-", "-", "-", "failed"]
            print("  ".join(f"{c:>14}" for c in row + [f"{1e3 * seconds:.1f}"]))
        print(f"{objective} {levels}: median design time {1e3 * statistics.median(times):.1f} ms,"
              f" worst {1e3 * max(times):.1f} ms; failed moves: {failures or 'none'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--zvd-repeats", type=int, default=3)
    parser.add_argument("--tick", type=float, default=None,
                        help="print the tick-aware table for this tick (s) instead")
    parser.add_argument("--tolerance", type=float, default=1e-6,
                        help="residual bound of the tick-aware table (levels)")
    parser.add_argument("--min-interval", type=float, default=0.0,
                        help="minimum interval between switches of the tick-aware table (s)")
    args = parser.parse_args()
    plant = qc.Plant.thesis()
    if args.tick is not None:
        tick_table(plant, args.tick, args.tolerance, args.repeats, args.min_interval)
        return
    qc.saccade(plant, 0, 4)  # warm imports
    print(f"median design time per move [ms] over {args.repeats} repeats, thesis plant")
    header = ["N"] + [f"{o} {lv}" for o, lv in MODES] + ["peer nested loops", "peer/ours",
                                                         "agree"]
    print("  ".join(f"{h:>22}" for h in header))
    print("(peer/ours: the peer against min_switches bounded, the same objective)")
    agreements = 0
    per_mode: dict[str, list[float]] = {f"{o} {lv}": [] for o, lv in MODES}
    peers, ratios = [], []
    for n in range(1, 17):
        row = [f"{n:>22d}"]
        for objective, levels in MODES:
            robust = "zvd" if levels.endswith("zvd") else "none"
            mode = levels.split()[0]
            repeats = args.zvd_repeats if robust == "zvd" else args.repeats
            options = {"objective": objective, "levels": mode, "robust": robust}
            seconds = median_seconds(lambda o=options, n=n: qc.saccade(plant, 0, n, **o), repeats)
            per_mode[f"{objective} {levels}"].append(seconds)
            row.append(f"{1e3 * seconds:>22.2f}")
        peer = median_seconds(lambda n=n: peer_msdsvs(plant, n), args.repeats)
        ours = per_mode["min_switches bounded"][-1]
        peers.append(peer)
        ratios.append(peer / ours)
        mine = qc.saccade(plant, 0, n)
        found = peer_msdsvs(plant, n)
        agree = (found is not None and sum(map(abs, found[0])) == mine.n_switches
                 and abs(found[1] - mine.end_time) < 1e-6)
        agreements += agree
        row += [f"{1e3 * peer:>22.1f}", f"{peer / ours:>22.1f}",
                f"{'yes' if agree else 'NO ' + str(found):>22}"]
        print("  ".join(row))
    medians = ["median"] + [f"{1e3 * statistics.median(v):.2f}" for v in per_mode.values()]
    medians += [f"{1e3 * statistics.median(peers):.1f}", f"{statistics.median(ratios):.1f}"]
    print("  ".join(f"{m:>22}" for m in medians))
    print(f"peer agrees with ours on {agreements} of 16 moves")
    target = 1e3 * statistics.median(per_mode["min_switches bounded"])
    print(f"min_switches bounded: median {target:.2f} ms per move (target <= 50 ms): "
          f"{'met' if target <= 50 else 'NOT met'}")


if __name__ == "__main__":
    main()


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
    plant = qc.Plant.thesis()
    qc.saccade(plant, 0, 4)  # warm imports
    out = []
    for n in (2,) if quick else (4, 8, 12):
        repeats = 1 if quick else 3
        ours, peer = _side_by_side(lambda n=n: qc.saccade(plant, 0, n),
                                   lambda n=n: peer_msdsvs(plant, n), repeats)
        found, mine = peer_msdsvs(plant, n), qc.saccade(plant, 0, n)
        agree = (found is not None and sum(map(abs, found[0])) == mine.n_switches
                 and abs(found[1] - mine.end_time) < 1e-6)
        out.append((f"MSDSVS 0->{n}, min_switches bounded", ours, peer,
                    f"published nested-loop recipe + scipy root; same answer: {'yes' if agree else 'NO'}"))
    return out
