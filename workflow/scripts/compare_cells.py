"""Predicted a-p anisotropy of a simulated step vs segmented cells (centroid + axes CSV).

Calls :func:`spharm_mech.stages.compare.compare_cells` (``spharm-mech compare-cells``)
with the rule's ``compare`` keys max_distance, n_boot, seed. Writes metrics.csv (tidy),
cells.csv, report.json and anisotropy.png into the output folder.
"""

from _common import comparison_script, registration_params


def run(reference: str, deformed: str, cells: str, out_dir: str, params: dict, log) -> None:
    from spharm_mech.analysis.config import CELL_COMPARE_KEYS, CompareConfig
    from spharm_mech.stages.compare import compare_cells
    from spharm_mech.stages.config import config_from, given

    rest, registration = registration_params(params)
    config = given(config_from(CompareConfig, rest, "compare"))
    keys = {k: config[k] for k in CELL_COMPARE_KEYS}
    table = compare_cells(reference, deformed, cells, out_dir, **keys, **registration, log=log)
    log(table.to_string())


comparison_script(
    __doc__,
    run,
    ("cells", "cells CSV (centroids + semi-axes or covariance)"),
    '{"max_distance": 20}',
    globals(),
)
