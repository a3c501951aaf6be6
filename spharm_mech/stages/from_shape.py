"""An existing SH shape (``.shp3`` + optional JSON sidecar) into the chain at the canonical pose.

The samples table's ``shape`` column: e.g. the original's ``vfi_result.shp3``, the only
embryo with the dorsal field the paper's dorsal-band map needs. No surfacing or fitting:
the shape is truncated to ``reconstruct.lmax`` if it is finer, then put in the canonical
pose (:func:`spharm_mech.fit.pipeline.align_shape`, oriented by
``reconstruct.ventral_field`` / ``anterior_field``) when ``reconstruct.align``, then
zero-padded to ``reconstruct.lmax`` if it is coarser: the same surface and fields, with
the degrees the mechanics may deform (its unknowns are the shape's coefficients, e.g. the
regime map at L = 48 on the L = 36 embryo). Padding after the alignment keeps the
alignment that of the data's own degrees. The sidecar records the transform
(``alignment``, from the file's frame) like a reconstruction's, so tracks and cells given
in the file's frame are registered alike, and ``source_shape`` the file and its degree.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.surface.shape import SHShape

PathLike = str | os.PathLike


def from_shape(
    shape_path: PathLike,
    output: PathLike,
    *,
    config: ReconstructConfig | None = None,
    progress: Callable[[str], None] | None = None,
) -> SHShape:
    """Read, truncate, align, zero-pad and write a shape; returns the written shape.

    Parameters
    ----------
    shape_path : path-like
        ``.shp3`` (ours or the original's; its sidecar ``<file>.json`` is read if present).
    output : path-like
        The ``.shp3`` to write (``<output>.json`` gets the sidecar).
    config : ReconstructConfig, optional
        Only ``lmax`` (the written shape's degree), ``align``, ``ventral_field`` and
        ``anterior_field`` are used.
    """
    from dataclasses import asdict

    from spharm_mech.fit.pipeline import align_shape
    from spharm_mech.io.shp3 import read_shp3, write_shp3

    config = config or ReconstructConfig()
    say = progress or (lambda line: None)
    t0 = time.perf_counter()
    shape = read_shp3(shape_path)
    source_lmax = shape.lmax
    if config.lmax < shape.lmax:
        shape = shape.truncate(config.lmax)
    metadata = dict(shape.metadata)
    metadata["source_shape"] = {"path": str(shape_path), "lmax": source_lmax}
    if config.align:
        try:
            shape, transform = align_shape(
                shape, ventral_field=config.ventral_field, anterior_field=config.anterior_field
            )
        except InputError as exc:
            raise InputError(f"{shape_path}: {exc}") from None
        metadata["alignment"] = {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in transform.items()
        }
        say(
            f"align: ventral field {transform['ventral_field']}, anterior field "
            f"{transform['anterior_field']}"
        )
    if config.lmax > shape.lmax:
        shape = shape.truncate(config.lmax)  # zero coefficients above the data's degree
    metadata.update(
        {k: v for k, v in shape.metadata.items() if k not in ("alignment", "source_shape")}
    )
    metadata["config"] = asdict(config)
    metadata["timings_s"] = {"total": time.perf_counter() - t0}
    shape = shape.copy(metadata=metadata)
    write_shp3(shape, output)
    if shape.lmax > source_lmax:
        change = "zero-padded"
    elif shape.lmax < source_lmax:
        change = "truncated"
    else:
        change = "as read"
    say(
        f"shape {shape_path}: L={source_lmax} -> {shape.lmax} ({change}), "
        f"{len(shape.fields)} fields"
    )
    return shape
