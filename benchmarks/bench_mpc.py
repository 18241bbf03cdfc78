"""MPC peer: median solve time per controller sample, direct Clarabel vs cvxpy (same process).

Run: ``python benchmarks/bench_mpc.py [--samples N]``

For each Table 13 scenario and Fig 73 the MPC design (``qcontrol.synth.mpc``) is run once
and its per-sample solve times are taken from ``meta["solve_time_s"]`` (the condensed QP,
Clarabel updated with the new linear term and re-solved: no re-canonicalisation).  The
peer replays the *same* states and references through the Parameter-ised cvxpy form of
the same problem (:meth:`MpcProblem.cvxpy_problem`, built once, ``problem.solve(solver=
cp.CLARABEL)`` per sample) for the first ``N`` samples and checks that the first moves
agree.  Real-time budget: 1 ms per sample (1 kHz).  Set ``OPENBLAS_NUM_THREADS=1`` on a
shared machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from pathlib import Path

import cvxpy as cp
import numpy as np

import qcontrol as qc
from qcontrol.synth.mpc import MpcProblem
from qcontrol.synth.mpc.tracker import _riccati, _zoh
from qcontrol.synth.pwm import level_model

SCENARIOS = ("table13_test1", "table13_test2", "table13_test3", "table13_test4",
             "fig73_slow_ramp")
ROOT = Path(__file__).resolve().parents[1] / "scenarios"


def _replay(plant: qc.Plant, samples: int, horizon: int = 30) -> tuple[list[float], list[float], float]:
    """Direct and cvxpy solve times on the same random-walk states (``samples`` of them)."""
    system = level_model(plant)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    phi, gamma = _zoh(a, b, 1e-3)
    q = 1e3 * (c.T @ c)
    qp = MpcProblem(phi, gamma, q, _riccati(phi, gamma, q, 1.0), 1.0, horizon, (0.0, 1.0))
    problem, u_var, (x0, x_ref, u_ref) = qp.cvxpy_problem()
    rng = np.random.default_rng(0)
    direct, peer, worst = [], [], 0.0
    rest = -np.linalg.solve(a, b).reshape(-1)
    for k in range(samples):
        level = 0.5 + 0.6 * np.sin(k / 40.0)  # a reference that runs into the bounds
        state = rest * (0.5 + 0.5 * np.sin(k / 37.0)) + rng.normal(0, 0.01, a.shape[0])
        refs = np.outer(np.full(horizon, level), rest)
        inputs = np.full(horizon, level)
        started = time.perf_counter()
        u, status = qp.solve(state, refs, inputs)
        direct.append(time.perf_counter() - started)
        x0.value, x_ref.value, u_ref.value = state, refs, inputs
        started = time.perf_counter()
        problem.solve(solver=cp.CLARABEL, warm_start=True)
        peer.append(time.perf_counter() - started)
        worst = max(worst, float(abs(u_var.value[0] - u[0])))
    return direct, peer, worst


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200, help="samples replayed through cvxpy")
    args = parser.parse_args(argv)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, "
          f"load average {os.getloadavg()[0]:.2f}")
    print("| scenario | MPC variant | samples | median [ms] | p95 [ms] | max [ms] |")
    print("|---|---|---|---|---|---|")
    for name in SCENARIOS:
        scenario = qc.load_scenario(ROOT / f"{name}.yaml")
        result = qc.run_scenario(dataclasses.replace(scenario, methods=tuple(
            m for m in scenario.methods if m.method.name == "mpc")))
        for r in result.results:
            timing = r.command.meta["solve_time_s"]
            print(f"| {name} | {r.method} | {r.command.meta['samples']} | "
                  f"{1e3 * timing['median']:.3f} | {1e3 * timing['p95']:.3f} | "
                  f"{1e3 * timing['max']:.3f} |")
    print()
    print("| plant | direct Clarabel median [ms] | cvxpy Parameter problem.solve() median [ms] | "
          "ratio | max |u0 difference| |")
    print("|---|---|---|---|---|")
    for label, plant in (("3rd order (Table 13)", qc.Plant.thesis(order=3)),
                         ("2nd order (Fig 73)", qc.Plant.thesis().for_move(0, 1))):
        direct, peer, worst = _replay(plant, args.samples)
        d, p = statistics.median(direct), statistics.median(peer)
        print(f"| {label} | {1e3 * d:.3f} | {1e3 * p:.3f} | {p / d:.1f}x | {worst:.1e} |")


if __name__ == "__main__":
    main()


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    """Per-sample MPC solve: Clarabel built once and updated, vs cvxpy's Parameter problem."""
    direct, peer, _ = _replay(qc.Plant.thesis(order=3), 40 if quick else 200)
    return [("MPC solve per sample, 3rd order, horizon 30", statistics.median(direct),
             statistics.median(peer), "cvxpy Parameter problem.solve() (Clarabel), same states")]
