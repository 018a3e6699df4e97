"""Helpers shared by the benchmark scripts: the median wall time of repeated calls, the ``--repeats`` option."""
import argparse
import time

import numpy as np


def median_time(fn, repeats: int = 3, clock=time.perf_counter) -> float:
    """Median time [s] of ``repeats`` calls of ``fn()`` on ``clock`` (wall time; ``time.process_time`` for CPU
    time) (medians: the machine is noisy)."""
    ts = []
    for _ in range(repeats):
        t = clock()
        fn()
        ts.append(clock() - t)
    return float(np.median(ts))


def repeats_option(doc: str, default: int) -> int:
    """The ``--repeats`` option of a benchmark script run on its own, with its docstring ``doc`` as the help."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=default)
    return ap.parse_args().repeats
