"""Compare the numeric outputs of two workflow runs (local vs SLURM) file by file.

    python tests/slurm/compare_results.py RUN_A/results RUN_B/results [--rtol 1e-9]

Compared: every *.csv (pandas, column by column), *.json (recursively), *.shp3 and
*.yaml (text tokens: numbers numerically, the rest exactly) and *.vtk (meshio: points,
cells, point data). Figures (*.png), viewer pages (*.html) and logs/benchmarks are not
compared. Measured timings (wall_time, timings_s, time_*_s) are skipped: they differ
between any two runs.

Floats must agree within |a - b| <= rtol * max(|a|, |b|) + atol (rtol 1e-9, atol 1e-12
by default: both runs use 2 threads, but BLAS reductions may be scheduled differently
on a SLURM node). The report says how many files were byte-identical and the largest
relative difference seen. Exit 0 if everything agrees, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

SKIP_DIRS = {"logs", "benchmarks"}
SKIP_SUFFIXES = {".png", ".html"}
TIMING_KEY = re.compile(r"^(wall_time|point_wall_time|point_cpu_time|timings?(_s)?|time_.*_s)$")
NUMBER = re.compile(
    r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?|(?<![A-Za-z_])[-+]?(?:nan|inf)\b"
)


class Comparer:
    def __init__(self, rtol: float, atol: float):
        self.rtol, self.atol = rtol, atol
        self.max_rel = 0.0
        self.values = 0
        self.problems: list[str] = []

    def number(self, a: float, b: float, where: str) -> None:
        self.values += 1
        if isinstance(a, bool) or isinstance(b, bool):
            if a != b:
                self.problems.append(f"{where}: {a!r} != {b!r}")
            return
        a, b = float(a), float(b)
        if math.isnan(a) and math.isnan(b):
            return
        if a == b:
            return
        diff = abs(a - b)
        scale = max(abs(a), abs(b))
        if scale > 0:
            self.max_rel = max(self.max_rel, diff / scale)
        if not diff <= self.rtol * scale + self.atol:
            self.problems.append(f"{where}: {a!r} != {b!r} (|diff| {diff:.3g})")

    def tree(self, a, b, where: str) -> None:
        if isinstance(a, dict) and isinstance(b, dict):
            if set(a) != set(b):
                self.problems.append(f"{where}: keys differ {sorted(set(a) ^ set(b))}")
            for k in sorted(set(a) & set(b)):
                if not TIMING_KEY.match(str(k)):
                    self.tree(a[k], b[k], f"{where}.{k}")
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                self.problems.append(f"{where}: lengths {len(a)} != {len(b)}")
            for i, (x, y) in enumerate(zip(a, b, strict=False)):
                self.tree(x, y, f"{where}[{i}]")
        elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
            self.number(a, b, where)
        elif a != b:
            self.problems.append(f"{where}: {a!r} != {b!r}")

    def text(self, a: str, b: str, where: str) -> None:
        ta, tb = NUMBER.split(a), NUMBER.split(b)
        na, nb = NUMBER.findall(a), NUMBER.findall(b)
        if ta != tb or len(na) != len(nb):
            self.problems.append(f"{where}: non-numeric text differs")
            return
        for i, (x, y) in enumerate(zip(na, nb, strict=True)):
            self.number(float(x), float(y), f"{where}[number {i}]")

    def csv(self, pa: Path, pb: Path, where: str) -> None:
        import pandas as pd

        da, db = pd.read_csv(pa), pd.read_csv(pb)
        if list(da.columns) != list(db.columns) or len(da) != len(db):
            self.problems.append(f"{where}: columns/rows differ")
            return
        for col in da.columns:
            if TIMING_KEY.match(col):
                continue
            for i, (x, y) in enumerate(zip(da[col].tolist(), db[col].tolist(), strict=True)):
                if isinstance(x, (int, float)) and isinstance(y, (int, float)):
                    self.number(x, y, f"{where}[{i}, {col}]")
                elif x != y:
                    self.problems.append(f"{where}[{i}, {col}]: {x!r} != {y!r}")

    def vtk(self, pa: Path, pb: Path, where: str) -> None:
        import meshio
        import numpy as np

        ma, mb = meshio.read(pa), meshio.read(pb)
        arrays = [("points", ma.points, mb.points)]
        if len(ma.cells) != len(mb.cells):
            self.problems.append(f"{where}: cell blocks differ")
        for i, (ca, cb) in enumerate(zip(ma.cells, mb.cells, strict=False)):
            if ca.type != cb.type or not np.array_equal(ca.data, cb.data):
                self.problems.append(f"{where}: cells[{i}] differ")
        if set(ma.point_data) != set(mb.point_data):
            self.problems.append(f"{where}: point data {sorted(ma.point_data)} differ")
        for name in sorted(set(ma.point_data) & set(mb.point_data)):
            arrays.append((f"point_data[{name}]", ma.point_data[name], mb.point_data[name]))
        for name, x, y in arrays:
            x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
            if x.shape != y.shape:
                self.problems.append(f"{where}: {name} shapes {x.shape} != {y.shape}")
                continue
            diff = np.abs(x - y)
            scale = np.maximum(np.abs(x), np.abs(y))
            self.values += x.size
            nz = scale > 0
            if nz.any():
                self.max_rel = max(self.max_rel, float((diff[nz] / scale[nz]).max()))
            bad = ~(diff <= self.rtol * scale + self.atol)
            if bad.any():
                self.problems.append(f"{where}: {name}: {int(bad.sum())} values differ")


def files(root: Path) -> dict[str, Path]:
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if p.is_file() and not (set(rel.parts) & SKIP_DIRS) and p.suffix not in SKIP_SUFFIXES:
            out[rel.as_posix()] = p
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--atol", type=float, default=1e-12)
    args = ap.parse_args(argv)
    fa, fb = files(args.a), files(args.b)
    cmp = Comparer(args.rtol, args.atol)
    if set(fa) != set(fb):
        cmp.problems.append(f"file sets differ: {sorted(set(fa) ^ set(fb))}")
    identical = 0
    common = sorted(set(fa) & set(fb))
    for rel in common:
        pa, pb = fa[rel], fb[rel]
        if pa.read_bytes() == pb.read_bytes():
            identical += 1
            continue
        if pa.suffix == ".csv":
            cmp.csv(pa, pb, rel)
        elif pa.suffix == ".json":
            cmp.tree(json.loads(pa.read_text()), json.loads(pb.read_text()), rel)
        elif pa.suffix == ".vtk":
            cmp.vtk(pa, pb, rel)
        else:
            cmp.text(pa.read_text(), pb.read_text(), rel)
    for p in cmp.problems[:30]:
        print(f"  DIFF {p}")
    if len(cmp.problems) > 30:
        print(f"  ... and {len(cmp.problems) - 30} more")
    print(
        f"compare: {len(common)} files ({identical} byte-identical, the rest compared "
        f"numerically over {cmp.values} values, timings skipped); max relative "
        f"difference {cmp.max_rel:.3g} (allowed rtol {args.rtol:g}, atol {args.atol:g}); "
        f"{len(cmp.problems)} mismatches"
    )
    return 0 if not cmp.problems else 1


if __name__ == "__main__":
    sys.exit(main())
