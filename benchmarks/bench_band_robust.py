"""Band-robust saccades (0 -> 4, thesis plant): the time / switches / robustness trade-off.

Run: ``python benchmarks/bench_band_robust.py [--out band_robust_tradeoff.png]``

For each residual limit (2, 3, 5, 10 % of the move over +-10 % of the natural frequency)
:func:`qcontrol.synth.saccade.band.design_band_robust` is run once with a budget of 28
toggles and 7 events; every candidate pattern's optimum is kept, so the fastest command
within any smaller budget is read off the same run.  Prints one table row per
(limit, budget) step of the front with the design time of the run, and writes the figure
(:func:`qcontrol.plots.saccade.tradeoff_figure`) beside the ZVD-like robust MSDSVS
commands for reference.
"""

from __future__ import annotations

import argparse
import time

import qcontrol as qc
from qcontrol.plots.saccade import tradeoff_figure
from qcontrol.synth.saccade.band import design_band_robust
from qcontrol.synth.saccade.sensitivity import max_residual

LIMITS = (2.0, 3.0, 5.0, 10.0)
BUDGET = 28


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="band_robust_tradeoff.png")
    args = parser.parse_args(argv)
    plant = qc.Plant.thesis()
    fronts = []
    print("| limit % | budget | pattern | switches | last switch ms | worst residual % | run s |")
    print("|---|---|---|---|---|---|---|")
    for limit in LIMITS:
        started = time.perf_counter()
        design = design_band_robust(plant, 0, 4, limit_pct=limit, max_switches=BUDGET)
        seconds = time.perf_counter() - started
        feasible = [c for c in design.candidates if c.feasible]
        fronts.append((limit, [(c.switches, c.last_switch, 100 * c.worst_residual)
                               for c in feasible]))
        best_end = float("inf")
        for c in sorted(feasible, key=lambda c: (c.switches, c.last_switch)):
            if c.last_switch < best_end - 1e-9:  # a step of the front
                best_end = c.last_switch
                print(f"| {limit:g} | {c.switches} | {c.timeline.deltas.tolist()} | {c.switches} | "
                      f"{1e3 * c.last_switch:.2f} | {100 * c.worst_residual:.2f} | {seconds:.1f} |")
    references = []
    for label, kwargs in (("ZVD-like (min_switches)", {}),
                          ("ZVD-like (min_time, actuator)", {"objective": "min_time",
                                                             "levels": "actuator"})):
        tl = qc.saccade(plant, 0, 4, robust="zvd", **kwargs)
        references.append((label, tl.n_switches, tl.end_time, 100 * max_residual(plant, tl)))
        print(f"reference {label}: {tl.deltas.tolist()}, {tl.n_switches} switches, "
              f"{1e3 * tl.end_time:.2f} ms, {references[-1][3]:.2f} %")
    fig = tradeoff_figure(fronts, budget=BUDGET, references=references,
                          title="0 -> 4, thesis plant, +-10 % natural-frequency band")
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    """The band-robust design (5 %, <= 20 toggles) against the ZVD-like robust MSDSVS search.

    Different answers (the peer is slower to settle, 1.43 % at 71.5 ms): the ratio says what
    the casadi design costs beside the design it improves on, not a like-for-like speed-up.
    """
    import statistics

    plant = qc.Plant.thesis()
    ours, peer = [], []
    for _ in range(1 if quick else 3):
        started = time.perf_counter()
        design_band_robust(plant, 0, 4, limit_pct=5.0, max_switches=20)
        ours.append(time.perf_counter() - started)
        started = time.perf_counter()
        qc.saccade(plant, 0, 4, robust="zvd")
        peer.append(time.perf_counter() - started)
    return [("band_robust 0->4, <= 5 % over +-10 % fn, <= 20 toggles", statistics.median(ours),
             statistics.median(peer), "peer: robust='zvd' MSDSVS (a different, slower command)")]
