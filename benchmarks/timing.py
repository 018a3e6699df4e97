"""Helpers shared by the benchmark scripts: the median wall time of repeated calls, the ``--repeats`` option."""
import argparse
import time

import numpy as np


def median_time(fn, repeats: int = 3) -> float:
    """Median wall time [s] of ``repeats`` calls of ``fn()`` (medians: the machine is noisy)."""
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def repeats_option(doc: str, default: int) -> int:
    """The ``--repeats`` option of a benchmark script run on its own, with its docstring ``doc`` as the help."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=default)
    return ap.parse_args().repeats
