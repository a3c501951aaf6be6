"""Triangulated shape as VTK for ParaView: every field, curvature, normals per vertex.

Calls :func:`spharm_mech.stages.shapes.export_mesh` (``spharm-mech export``). With
``--reference`` (the undeformed shape; or its sagittal mirror projection when the
simulation imposed mirror symmetry: ``--mirror/--no-mirror``, default as the step's
sidecar says), also the displacement at each material point: ``displacement`` (um,
3-vector), ``displacement_magnitude`` and ``displacement_normal`` (negative = inward).
"""

import argparse

from _common import mirror_param, run_script

from spharm_mech.stages.config import ExportConfig  # import-light: no numpy yet


def run(shape: str, output: str, level: int, reference=None, mirror=None, log=print) -> None:
    from spharm_mech.stages.shapes import export_mesh

    export_mesh(shape, output, ExportConfig(level), reference=reference, mirror=mirror, log=log)


def _args(p):
    p.add_argument("shape", help="a .shp3 file")
    p.add_argument("-o", "--output", required=True, help="output .vtk/.vtu/.ply")
    p.add_argument("--level", type=int, default=ExportConfig.level, help="icosphere level")
    p.add_argument("--reference", help="undeformed .shp3: add per-vertex displacement")
    p.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the run had mirror: true/false, so the reference is mirror-projected or not "
        "(default: as the step's sidecar says)",
    )


def _smk(s, log):
    ref = s.input.get("reference")
    run(s.input.shape, s.output.mesh, int(s.params.level), ref, mirror_param(dict(s.params)), log)


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.output, a.level, a.reference, a.mirror, log),
    _smk,
    globals(),
)
