"""The rigid transform of observations into a shape's frame, from JSON.

``{"rotation": 3×3, "translation": 3}`` or ``{"matrix": 4×4}``, meaning
``x_canonical = rotation @ x + translation`` — the ``transform`` that
:func:`~spharm_mech.surface.align.canonical_alignment` returns and the sidecar records.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.surface.registration import RigidTransform

PathLike = str | os.PathLike


def read_transform(path: PathLike) -> RigidTransform:
    """A rigid transform from JSON ``{"rotation": 3×3, "translation": 3}`` or ``{"matrix": 4×4}``.

    ``x_canonical = rotation @ x + translation`` — the ``transform`` that
    :func:`~spharm_mech.surface.align.canonical_alignment` returns.
    """
    path = Path(path)
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read transform ({exc})") from None
    return transform_from_dict(data, str(path))


def transform_from_dict(data: Mapping | RigidTransform, where: str = "transform") -> RigidTransform:
    """See :func:`read_transform`."""
    if isinstance(data, RigidTransform):
        return data
    if "matrix" in data:
        m = np.asarray(data["matrix"], dtype=float)
        if m.shape != (4, 4):
            raise InputError(f"{where}: matrix must be 4x4")
        rot, trans = m[:3, :3], m[:3, 3]
    elif "rotation" in data:
        rot = np.asarray(data["rotation"], dtype=float)
        trans = np.asarray(data.get("translation", np.zeros(3)), dtype=float)
    else:
        raise InputError(f"{where}: needs 'rotation' (+ 'translation') or a 4x4 'matrix'")
    if rot.shape != (3, 3) or trans.shape != (3,):
        raise InputError(f"{where}: rotation must be 3x3 and translation 3 values")
    if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6):
        raise InputError(f"{where}: rotation is not orthogonal")
    return RigidTransform(rot, trans)
