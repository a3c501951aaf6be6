"""Angular (theta, phi) maps and 3D views of a shape, one PNG pair per field.

Stage :func:`spharm_mech.stages.reconstruct.plot_shape`; by hand ``spharm-mech plot``.
"""

import os

from _common import run_script


def _smk(s, log) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from spharm_mech.stages.reconstruct import plot_shape

    fields, level = list(s.params.fields), int(s.params.level)
    for path in plot_shape(s.input.shape, os.path.dirname(s.output[0]), fields=fields, level=level):
        log(f"figure: {path}")
    missing = [p for p in s.output if not os.path.exists(p)]
    if missing:
        raise RuntimeError(f"plot_shape did not write {missing}")


run_script(__doc__, "plot", _smk, globals())
