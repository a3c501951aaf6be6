"""Snakemake script: one-row CSV of a shape's measures (area, volume, curvature integrals)."""

import pandas as pd

from spharm_mech.io.shp3 import read_shp3

snakemake = globals()["snakemake"]  # injected by Snakemake's script directive
shape = read_shp3(snakemake.input.shape)
row = {k: v for k, v in shape.measure().items() if k != "fields"}
row["n_fields"] = len(shape.fields)
pd.DataFrame([row]).to_csv(snakemake.output.table, index=False, float_format="%.12g")
with open(snakemake.log[0], "w") as log:
    log.write(f"measured {snakemake.input.shape}: {row}\n")
