"""Small pure helpers for the Snakemake workflow's configuration (no numpy, no I/O beyond headers).

The Snakefile is parsed by every cluster job, so what it needs at parse time
lives here and imports nothing heavy. The JSON schemas in
``workflow/schemas/`` carry types, ranges and defaults; this module adds what
a schema cannot check: which genes a sample provides, which genes an
activity event needs, and how a scenario's simulation config is assembled
from the shared ``simulation:`` block.

The stage parameters' defaults are those of the package's dataclasses
(:class:`spharm_mech.fit.config.ReconstructConfig`,
:class:`spharm_mech.mechanics.simulate.SimulationConfig`, ...); the schema
repeats them so that ``snakemake.utils.validate`` can fill them in, and
``tests/test_workflow_config.py`` checks that both agree.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

from spharm_mech.genes import GENE_ALIASES, base_name, matching_fields  # noqa: F401 (re-exported)

#: Genes of the synthetic embryo (:data:`spharm_mech.synthetic.embryo.GENES`).
SYNTHETIC_GENES = ("sna", "twi", "hkb", "dl", "Dfd", "eve", "ftz")

#: Default genes per activity kind (:data:`spharm_mech.activity.events.DEFAULT_GENES`).
DEFAULT_EVENT_GENES = {
    "mesoderm": ("sna", "twi"),
    "dorsal_band": ("dl",),
    "gradient": ("dl",),
    "expression": ("Dfd",),
}


#: Columns of a points table that are coordinates, not genes.
COORDINATE_COLUMNS = {"x", "y", "z", "xcoord", "ycoord", "zcoord", "position_x", "position_y"}

#: Columns of ``config/samples.tsv``.
SAMPLE_COLUMNS = ("sample", "points", "genes", "mesh", "shape", "tracks", "cells")

#: Optional samples-table columns: how to read the sample's tracks file (column mapping as
#: ``ROLE=COLUMN,...`` or a YAML file, µm per unit, minutes per unit, accept 2D tracks);
#: see :func:`spharm_mech.io.tracks.track_options`.
TRACK_OPTION_COLUMNS = ("tracks_columns", "tracks_scale", "tracks_time_scale", "tracks_allow_2d")
SAMPLE_COLUMNS = (*SAMPLE_COLUMNS, *TRACK_OPTION_COLUMNS)

#: Value of ``points`` selecting the embedded synthetic embryo.
SYNTHETIC = "synthetic"


class WorkflowConfigError(ValueError):
    """A configuration problem found at parse time; the message names the key or file."""


def gene_available(gene: str, fields: Iterable[str]) -> bool:
    """True if ``gene`` (or an alias) names exactly one of ``fields``."""
    fields = list(fields)
    if gene in fields:
        return True
    return len(matching_fields(gene, fields)) == 1


def event_genes(event: Mapping) -> list[str]:
    """Genes an activity event reads: its ``genes`` (or the kind's default) and its repressor."""
    genes = event.get("genes")
    kind = event.get("kind", "mesoderm")
    names = list(genes) if genes else list(DEFAULT_EVENT_GENES.get(kind, ()))
    repressor = event.get("repressor", "hkb")
    if repressor is not None and float(event.get("hkb_decay", 1.0)) != 0.0:
        names.append(repressor)
    return names


def header_columns(path: str | Path) -> list[str]:
    """Column names of a CSV/TSV/whitespace table (first line only)."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        first = fh.readline().strip()
    if "," in first:
        cols = first.split(",")
    elif "\t" in first:
        cols = first.split("\t")
    else:
        cols = first.split()
    return [c.strip().strip('"') for c in cols if c.strip()]


def sample_genes(row: Mapping) -> list[str] | None:
    """Gene names a sample provides, or None if unknown (PLY points: not checked here)."""
    points = row.get("points") or ""
    if row.get("shape"):
        return shp3_field_names(row["shape"])
    if points == SYNTHETIC:
        return list(SYNTHETIC_GENES)
    if row.get("genes"):
        return header_columns(row["genes"])
    if points:
        if Path(points).suffix.lower() == ".ply":
            return None
        cols = header_columns(points)
        return [c for c in cols if c.lower() not in COORDINATE_COLUMNS]
    return []  # a mesh carries no genes


def shp3_field_names(path: str | Path) -> list[str]:
    """Field names of a ``.shp3`` file from its tag line (the columns after x, y, z)."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for _ in range(20):  # the tag line follows the three header lines (and a blank)
            line = fh.readline()
            if not line:
                break
            tags = [t.strip().rstrip("]") for t in line.split("\t") if t.strip()]
            if tags[:3] == ["x", "y", "z"]:
                return tags[3:]
    raise WorkflowConfigError(f"{path}: no tag line 'x y z ...' in the .shp3 header")


def sample_track_options(row: Mapping, where: str = "samples table") -> dict:
    """The ``tracks_*`` columns of a samples row as keyword arguments of the tracks
    comparison (``columns``, ``scale``, ``time_scale``, ``allow_2d``; JSON-able), checked.

    Raises :class:`WorkflowConfigError` naming ``where`` for a bad value. The track reader
    (and pandas) is imported only when an option is set.
    """
    values = [row.get(k) or "" for k in TRACK_OPTION_COLUMNS]
    if not any(values):
        return {}
    from spharm_mech.errors import InputError
    from spharm_mech.io.tracks import track_options

    try:
        opts = track_options(*values, where=where, prefix="tracks_")
    except InputError as exc:
        raise WorkflowConfigError(str(exc)) from None
    return {
        "columns": opts.columns,
        "scale": list(opts.scale) if opts.scale else None,
        "time_scale": opts.time_scale,
        "allow_2d": opts.allow_2d,
    }


def resolve_path(value: str, data_dir: str | Path) -> str:
    """``{data_dir}`` in a samples-table path is replaced by the config's ``data_dir``."""
    return str(value).replace("{data_dir}", str(data_dir)) if value else ""


def check_samples(rows: list[dict], data_dir: str | Path) -> list[dict]:
    """Resolve and check the samples table; raise :class:`WorkflowConfigError` naming the file.

    Returns the rows with paths resolved and missing cells as ``""``.
    """
    seen: set[str] = set()
    out = []
    for i, raw in enumerate(rows, start=2):  # line 1 is the header
        row = {k: ("" if raw.get(k) is None else str(raw.get(k)).strip()) for k in SAMPLE_COLUMNS}
        row = {k: (v if v.lower() != "nan" else "") for k, v in row.items()}
        name = row["sample"]
        if name in seen:
            raise WorkflowConfigError(f"samples table line {i}: duplicate sample {name!r}")
        seen.add(name)
        if sum(bool(row[k]) for k in ("points", "mesh", "shape")) != 1:
            raise WorkflowConfigError(
                f"samples table line {i} (sample {name!r}): give exactly one of 'points', "
                "'mesh' or 'shape'"
            )
        for key in ("points", "genes", "mesh", "shape", "tracks", "cells"):
            if not row[key] or row[key] == SYNTHETIC:
                continue
            row[key] = resolve_path(row[key], data_dir)
            if not Path(row[key]).is_file():
                raise WorkflowConfigError(
                    f"samples table line {i} (sample {name!r}): {key} file {row[key]} not found"
                )
        if row["genes"] and not row["points"]:
            raise WorkflowConfigError(
                f"samples table line {i} (sample {name!r}): 'genes' needs a 'points' file"
            )
        if any(row[k] for k in TRACK_OPTION_COLUMNS):
            row["tracks_columns"] = resolve_path(row["tracks_columns"], data_dir)
            sample_track_options(row, f"samples table line {i} (sample {name!r})")
        out.append(row)
    if not out:
        raise WorkflowConfigError("samples table: no samples")
    return out


def scenario_config(config: Mapping, scenario: str) -> dict:
    """The simulation config of one scenario: ``simulation`` overlaid with the scenario's keys.

    Nested mappings (``material``, ``solver``) are merged key by key; ``events``
    and the rest replace; ``description`` is dropped.
    """
    base = copy.deepcopy(dict(config.get("simulation", {})))
    extra = copy.deepcopy(dict(config["scenarios"][scenario]))
    extra.pop("description", None)  # documentation only
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(base.get(key), Mapping):
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    return base


def check_scenarios(config: Mapping, samples: list[dict]) -> None:
    """Every gene an event names is present in every sample (aliases allowed)."""
    for scenario, spec in config.get("scenarios", {}).items():
        for j, event in enumerate(spec.get("events", [])):
            for gene in event_genes(event):
                for row in samples:
                    genes = sample_genes(row)
                    if genes is not None and not gene_available(gene, genes):
                        source = row["genes"] or row["points"] or row["mesh"]
                        raise WorkflowConfigError(
                            f"scenarios.{scenario}.events[{j}] ({event.get('name')!r}): gene "
                            f"{gene!r} not found in sample {row['sample']!r} ({source}); "
                            f"its genes: {', '.join(genes[:20]) or '(none)'}"
                        )


def check_finite(value, key: str = "config") -> None:
    """Refuse a NaN or infinite number anywhere in a (nested) config; the message names the key.

    JSON Schema's ``type: number`` and its bounds accept NaN (every comparison with
    NaN is false), so ``gamma_steps: [.nan]`` would pass ``validate`` and fail much
    later as a missing ``step00_gammanan`` file.
    """
    if isinstance(value, float) and not math.isfinite(value):
        raise WorkflowConfigError(f"{key}: must be a finite number, got {value!r}")
    if isinstance(value, Mapping):
        for k, v in value.items():
            check_finite(v, f"{key}.{k}" if key else str(k))
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            check_finite(v, f"{key}[{i}]")


def step_folders(gamma_steps: Iterable[float]) -> list[str]:
    """Folder names the simulate stage writes per γ step (``step00_gamma2`` ...)."""
    return [f"step{i:02d}_gamma{float(g):g}" for i, g in enumerate(gamma_steps)]


__all__ = [
    "SAMPLE_COLUMNS",
    "SYNTHETIC",
    "SYNTHETIC_GENES",
    "WorkflowConfigError",
    "check_finite",
    "check_samples",
    "check_scenarios",
    "event_genes",
    "gene_available",
    "header_columns",
    "sample_genes",
    "scenario_config",
    "step_folders",
]
