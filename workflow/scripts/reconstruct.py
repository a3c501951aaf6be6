"""Points (+ genes) or a mesh -> surface -> sphere map -> SH fit -> canonical pose (.shp3 + json).

Calls :func:`spharm_mech.stages.reconstruct.from_points` / ``from_mesh`` with a
:class:`~spharm_mech.fit.config.ReconstructConfig` built from the params mapping.
"""

from _common import load_params, run_script


def run(
    output: str, params: dict, *, points=None, genes=None, mesh=None, shape=None, log=print
) -> None:
    from spharm_mech.fit.config import ReconstructConfig
    from spharm_mech.stages.reconstruct import from_mesh, from_points

    config = ReconstructConfig(**params)
    if shape:  # an existing SH shape: truncate to lmax and align only
        from spharm_mech.stages.from_shape import from_shape

        m = from_shape(shape, output, config=config, progress=log).measure()
        log(f"shape {output}: L={m['lmax']}, area {m['area']:.6g} um^2, volume {m['volume']:.6g}")
        return
    if mesh:
        result = from_mesh(mesh, output, config=config, progress=log)
    else:
        result = from_points(points, output, genes=genes or None, config=config, progress=log)
    m = result.shape.measure()
    log(
        f"shape {output}: L={m['lmax']}, fields {m['fields']}, area {m['area']:.6g} um^2, "
        f"volume {m['volume']:.6g} um^3, {result.timings.get('total', 0):.1f} s"
    )


def _args(p):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--points", help="nuclei table / BDTNP geometry.txt / PLY points")
    src.add_argument("--mesh", help="triangle mesh (PLY/OBJ/STL/OFF)")
    src.add_argument("--shape", help="an SH shape (.shp3 [+ .json sidecar]): align only")
    p.add_argument("--genes", help="separate gene table (BDTNP dge.txt)")
    p.add_argument("-o", "--output", required=True, help="output .shp3")
    p.add_argument("--params", help="JSON object of ReconstructConfig keys (default: its defaults)")


def _smk(s, log):
    inputs = dict(s.input.items())
    run(
        s.output.shape,
        dict(s.params.reconstruct),
        points=inputs.get("points"),
        genes=inputs.get("genes"),
        mesh=inputs.get("mesh"),
        shape=inputs.get("shape"),
        log=log,
    )


run_script(
    __doc__,
    _args,
    lambda a, log: run(
        a.output,
        load_params(a.params),
        points=a.points,
        genes=a.genes,
        mesh=a.mesh,
        shape=a.shape,
        log=log,
    ),
    _smk,
    globals(),
)
