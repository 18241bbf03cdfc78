"""Test-suite configuration: one BLAS thread, and the hypothesis profiles.

OpenBLAS starts one thread per core; on a small machine shared with other work those
threads wait for each other (three LQR / rms-timing tests of ``test_pursuit_api.py`` took
4.5-8.2 s so, 2.4-3.5 s with one thread, at load 4 on two cores). The suite runs one test
at a time, so one BLAS thread is set here, before numpy is imported (an explicit
``OPENBLAS_NUM_THREADS`` is kept).

``ci`` (the default, and always under ``CI=true`` as ``.ci/run`` sets it) is deterministic:
each property test draws the same examples on every run and every machine, so its time
and its verdict do not change between runs. ``explore`` (opt-in,
``HYPOTHESIS_PROFILE=explore pytest``) draws fresh random examples and more of them where a
test does not fix its own ``max_examples``, to hunt for new counterexamples; a failure
prints a ``@reproduce_failure`` blob, and a found bug gets a deterministic test of its own.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # read once, when numpy loads OpenBLAS

from hypothesis import settings  # noqa: E402 - after the environment is set

settings.register_profile(
    "ci",
    derandomize=True,  # examples derived from each test's source: reproducible runs and times
    database=None,     # no replay of examples saved by earlier runs, so every run is the same
    deadline=None,     # wall-clock deadlines flake on a shared, loaded machine
    print_blob=True,   # a failure prints how to reproduce it
)
settings.register_profile(
    "explore",
    derandomize=False,
    deadline=None,
    print_blob=True,
    max_examples=1000,  # applies to the tests that do not set their own max_examples
)

_profile = "ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE", "ci")
if _profile not in ("ci", "explore"):
    raise ValueError(f"HYPOTHESIS_PROFILE={_profile!r} must be 'ci' or 'explore'")
settings.load_profile(_profile)
