"""SLSQP vs IPOPT on the jointly optimised pursuit timings (``objective="rms"``).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_solvers.py [--repeats N]``

The same problem (Algorithm 1's pattern kept, every tracking instant moved, ordering,
bounds and ``min_on_time_s`` floors as constraints, the MSE over the window sampled at
0.5 ms on the evaluation model) solved by scipy's SLSQP with the analytic gradient and by
IPOPT through CasADi with the exact gradient and Hessian of the symbolic closed form
(``rms_solver="slsqp"`` / ``"ipopt"`` of :class:`qcontrol.synth.pursuit.PursuitOptions`).
Every case of the Table 13 scenarios (tests 1-4) and of Tables 14-15 (tests 5-10) is
designed with both, interleaved, in this process; the table prints the median design time
of each, their ratio (SLSQP / IPOPT: above 1 means IPOPT is faster) and the resulting RMS
error over the window (degrees, the metric's 0.1 ms sampling).  Timings on a shared
machine are noisy; the ratio is the figure to read.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import qcontrol as qc
from qcontrol.synth.pursuit import PursuitOptions
from qcontrol.synth.pursuit.design import design_task

ROOT = Path(__file__).resolve().parents[1] / "scenarios"
FILES = ("table13_test1.yaml", "table13_test2.yaml", "table13_test3.yaml",
         "table13_test4.yaml", "table14_tests5_10.yaml")


def cases():
    for name in FILES:
        scenario = qc.load_scenario(ROOT / name)
        for label, task in scenario.cases:
            yield f"{scenario.name} {label}", scenario.plant, task


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    print("| case | SLSQP median s | IPOPT median s | ratio SLSQP/IPOPT | RMS SLSQP deg | "
          "RMS IPOPT deg | iterations SLSQP / IPOPT |")
    print("|---|---|---|---|---|---|---|")
    ratios = []
    for label, plant, task in cases():
        seconds = {"slsqp": [], "ipopt": []}
        designs = {}
        for _ in range(args.repeats):
            for solver in ("slsqp", "ipopt"):  # interleaved: both see the same load
                started = time.perf_counter()
                designs[solver] = design_task(plant, task, PursuitOptions(objective="rms",
                                                                          rms_solver=solver))
                seconds[solver].append(time.perf_counter() - started)
        medians = {k: statistics.median(v) for k, v in seconds.items()}
        ratio = medians["slsqp"] / medians["ipopt"]
        ratios.append(ratio)
        meta = {k: d.timeline.meta for k, d in designs.items()}
        print(f"| {label} | {medians['slsqp']:.3f} | {medians['ipopt']:.3f} | {ratio:.2f} | "
              f"{meta['slsqp']['rms_optimised_deg']:.6f} | {meta['ipopt']['rms_optimised_deg']:.6f} | "
              f"{meta['slsqp']['optimiser_iterations']} / {meta['ipopt']['optimiser_iterations']} |")
    print(f"\nmedian ratio SLSQP/IPOPT over {len(ratios)} cases: {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    """SLSQP (the default) as ours, IPOPT as the peer, interleaved per case."""
    chosen = list(cases())[:1 if quick else 4]
    out = []
    for label, plant, task in chosen:
        seconds = {"slsqp": [], "ipopt": []}
        for _ in range(1 if quick else 3):
            for solver in seconds:
                started = time.perf_counter()
                design_task(plant, task, PursuitOptions(objective="rms", rms_solver=solver))
                seconds[solver].append(time.perf_counter() - started)
        out.append((f"objective='rms' timings, {label}", statistics.median(seconds["slsqp"]),
                    statistics.median(seconds["ipopt"]), "SLSQP (default) vs IPOPT via CasADi, same problem"))
    return out
