"""The benchmark suite: ``python -m benchmarks [--quick]`` runs every ``bench_*.py`` module.

Each module stays a plain script (``python benchmarks/bench_x.py`` prints its own tables) and
joins the suite by defining one function, the suite's whole protocol::

    def rows(quick: bool) -> list[tuple[str, float, float, str]]:
        '''(case, ours median [s], peer median [s], note naming the peer) per case.'''

Ours and the peer run side by side in the same process (so their ratio survives a loaded
machine); ``quick`` is the CI smoke (tiny cases, few repeats).  See ``__main__.py``.
"""
