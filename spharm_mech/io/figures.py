"""Figure files: one way to write a matplotlib figure (PNG by the suffix) and close it.

Every module that draws a figure (``plot/``, ``analysis/``, ``mechanics/report.py``,
``fit/convergence.py``) ends with :func:`save_figure`, so where the folder is made and
when the figure is closed is stated once. It lives in ``io/``, the lowest layer those
packages share (docs/architecture.md, "Layers"); matplotlib is imported only here and
only when a figure is written.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["save_figure"]


def save_figure(
    fig,
    path: str | os.PathLike,
    *,
    tight_layout: bool = False,
    dpi: float | None = None,
    bbox_inches: str | None = None,
) -> Path:
    """Write ``fig`` to ``path`` (creating its folder), close it and return the path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path-like
        Output file; the format follows its suffix.
    tight_layout : bool
        Run ``fig.tight_layout()`` first.
    dpi : float, optional
        Resolution (default: the figure's own).
    bbox_inches : str, optional
        ``"tight"`` crops the saved image to what is drawn.

    Returns
    -------
    Path
    """
    import matplotlib.pyplot as plt

    if tight_layout:
        fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    options = {"dpi": dpi, "bbox_inches": bbox_inches}
    fig.savefig(path, **{k: v for k, v in options.items() if v is not None})
    plt.close(fig)
    return path
