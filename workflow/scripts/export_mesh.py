"""Snakemake script: triangulated shape with per-vertex fields as VTK for ParaView."""

from spharm_mech.io.mesh import export_shape
from spharm_mech.io.shp3 import read_shp3

snakemake = globals()["snakemake"]  # injected by Snakemake's script directive
path = export_shape(
    read_shp3(snakemake.input.shape), snakemake.output.mesh, level=int(snakemake.params.level)
)
with open(snakemake.log[0], "w") as log:
    log.write(f"wrote {path}\n")
