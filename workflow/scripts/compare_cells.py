"""Predicted a-p anisotropy of a simulated step vs segmented cells (centroid + axes CSV),
with the rule's ``compare`` keys max_distance, n_boot, seed. Writes metrics.csv (tidy),
cells.csv, report.json and anisotropy.png into the output folder.

Stage :func:`spharm_mech.stages.compare.compare_cells`; by hand ``spharm-mech compare-cells``.
"""

from _common import comparison_files, registration, run_script


def _smk(s, log) -> None:
    from spharm_mech.analysis.config import CELL_COMPARE_KEYS, CompareConfig
    from spharm_mech.stages.compare import compare_cells
    from spharm_mech.stages.config import config_from, given

    config = given(config_from(CompareConfig, dict(s.params.compare), "compare"))
    keys = {k: config[k] for k in CELL_COMPARE_KEYS}
    table = compare_cells(*comparison_files(s, "cells"), **keys, **registration(s), log=log)
    log(table.to_string())


run_script(__doc__, "compare-cells", _smk, globals())
