"""Predicted a-p anisotropy of a simulated step vs segmented cells (centroid + axes CSV).

Writes metrics.csv (tidy), cells.csv, report.json and anisotropy.png into the output folder.
"""

from _common import comparison_script

comparison_script(
    __doc__,
    globals(),
    stage="compare_cells",
    observations=("cells", "cells CSV (centroids + semi-axes or covariance)"),
    example='{"n_boot": 200}',
    keys=("max_distance", "n_boot", "seed"),
)
