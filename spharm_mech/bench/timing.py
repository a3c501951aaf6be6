"""Timing and memory helpers shared by the benchmarks, and where the real data is."""

from __future__ import annotations

import resource
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

#: The shared real-data folder (``../shared/data`` next to the project root).
DATA_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"


def median_time(func: Callable[[], object], repeats: int = 7) -> float:
    """Median wall time (s) of ``repeats`` calls of ``func`` after one warm-up call."""
    func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, MB (Linux ``ru_maxrss`` is in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
