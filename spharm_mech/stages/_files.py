"""Plumbing shared by the stage wrappers: an optional log, part timings, JSON outputs."""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterator, Mapping, MutableMapping
from pathlib import Path

import numpy as np


def quiet(log: Callable[[str], None] | None) -> Callable[[str], None]:
    """``log``, or a function that drops the lines."""
    return log or (lambda line: None)


@contextlib.contextmanager
def timed(timings: MutableMapping[str, float] | None, part: str) -> Iterator[None]:
    """Add the wall time of the block to ``timings[part]`` (s), if ``timings`` is given."""
    start = time.perf_counter()
    try:
        yield
    finally:
        if timings is not None:
            timings[part] = timings.get(part, 0.0) + time.perf_counter() - start


def write_json(path: Path, data: Mapping) -> None:
    """Indented JSON; numpy values as lists."""
    path.write_text(json.dumps(data, indent=2, default=lambda o: np.asarray(o).tolist()) + "\n")
