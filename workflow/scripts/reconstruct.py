"""Points (+ genes), a mesh or an SH shape -> aligned SH shape (.shp3 + json), with a
:class:`~spharm_mech.fit.config.ReconstructConfig` from the rule's ``reconstruct`` block.

Stage :func:`spharm_mech.stages.shapes.reconstruct_sample`; by hand
``spharm-mech reconstruct`` (the block's keys as options).
"""

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.fit.config import ReconstructConfig
    from spharm_mech.stages.config import config_from
    from spharm_mech.stages.shapes import reconstruct_sample

    config = config_from(ReconstructConfig, dict(s.params.reconstruct), "reconstruct")
    sources = {k: s.input.get(k) for k in ("points", "genes", "mesh", "shape")}
    reconstruct_sample(s.output.shape, config, **sources, log=log)


run_script(__doc__, "reconstruct", _smk, globals())
