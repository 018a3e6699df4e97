"""Timing helper shared by the benchmark scripts: the median wall time of repeated calls."""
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
