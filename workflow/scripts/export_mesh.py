"""Triangulated shape as VTK for ParaView: every field, curvature, normals per vertex.

With ``--reference`` (the undeformed shape; or, as for every analysis, its sagittal
mirror projection when the simulation imposed mirror symmetry: ``--mirror/--no-mirror``,
default as the step's sidecar says;
:func:`spharm_mech.analysis.reference.simulation_reference`), also the displacement at
each material point (fixed theta, phi): ``displacement`` (um, 3-vector),
``displacement_magnitude`` and ``displacement_normal`` (along the undeformed
outward normal; negative = inward).
"""

import argparse

from _common import mirror_param, run_script


def run(
    shape: str,
    output: str,
    level: int,
    reference: str | None = None,
    mirror: bool | None = None,
    log=print,
) -> None:
    import numpy as np

    from spharm_mech.analysis.reference import read_simulation_pair
    from spharm_mech.io.mesh import write_mesh
    from spharm_mech.io.shp3 import read_shp3

    if reference:
        ref, s, _ = read_simulation_pair(reference, shape, mirror, log)
    else:
        s = read_shp3(shape)
    tri = s.triangulate(level)
    local = s.local_geometry_at(tri.theta, tri.phi)
    data = dict(tri.point_fields)
    for key in ("mean_curvature", "gaussian_curvature", "normal"):
        data[key] = local[key]
    data["theta"], data["phi"] = tri.theta, tri.phi
    if reference:
        if ref.lmax != s.lmax:
            ref = ref.truncate(s.lmax)
        d = tri.verts - ref.positions(tri.theta, tri.phi)
        n0 = ref.local_geometry_at(tri.theta, tri.phi)["normal"]
        data["displacement"] = d
        data["displacement_magnitude"] = np.linalg.norm(d, axis=1)
        data["displacement_normal"] = np.einsum("ij,ij->i", d, n0)
        log(f"max displacement {data['displacement_magnitude'].max():.4g} um")
    write_mesh(output, tri.verts, tri.faces, data)
    log(f"mesh {output}: {len(tri.verts)} vertices, fields {sorted(data)}")


def _args(p):
    p.add_argument("shape", help="a .shp3 file")
    p.add_argument("-o", "--output", required=True, help="output .vtk/.vtu/.ply")
    p.add_argument("--level", type=int, default=5, help="icosphere level (5: 20,480 triangles)")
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
    mirror = mirror_param(dict(s.params))
    run(s.input.shape, s.output.mesh, int(s.params.level), ref, mirror, log)


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.output, a.level, a.reference, a.mirror, log),
    _smk,
    globals(),
)
