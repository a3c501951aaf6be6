"""Triangulated shape as VTK for ParaView: every field, curvature, normals per vertex.
With a reference (the undeformed shape, or its sagittal mirror projection when the run
imposed mirror symmetry) also the displacement of each material point: ``displacement``
(um, 3-vector), ``displacement_magnitude`` and ``displacement_normal`` (negative = inward).

Stage :func:`spharm_mech.stages.shapes.export_mesh`; by hand ``spharm-mech export``.
"""

from _common import mirror_param, run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.config import ExportConfig
    from spharm_mech.stages.shapes import export_mesh

    config = ExportConfig(int(s.params.level))
    ref, mirror = s.input.get("reference"), mirror_param(dict(s.params))
    export_mesh(s.input.shape, s.output.mesh, config, reference=ref, mirror=mirror, log=log)


run_script(__doc__, "export", _smk, globals())
