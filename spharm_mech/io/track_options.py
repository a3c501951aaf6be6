"""How a tracks file is read when it does not describe itself, and what reading it warns.

The options of :func:`spharm_mech.io.tracks.read_tracks` — a column mapping (role →
column), µm per coordinate unit, minutes per time unit, 2D allowed — parsed from command-line
strings, a samples-table row or a YAML file, each bad value a one-line
:class:`~spharm_mech.errors.InputError` naming where it came from; and
:class:`ObservationWarning`, the warning every observation reader and check gives (with a
count) for what it could handle.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spharm_mech.errors import InputError

#: Roles a column mapping can name (``track`` may also be spelled ``track_id``, ``t`` ``time``).
ROLES = ("track", "t", "frame", "x", "y", "z")
_ROLE_ALIASES = {"track_id": "track", "id": "track", "time": "t"}


class ObservationWarning(UserWarning):
    """Something about the observations was unusual but could be handled (with a count)."""


def _warn(message: str, log: Callable[[str], None] | None) -> None:
    warnings.warn(message, ObservationWarning, stacklevel=3)
    if log is not None:
        log(f"warning: {message}")


# -- options ------------------------------------------------------------------------------
@dataclass
class TrackOptions:
    """How to read a tracks table that is not self-describing.

    Attributes
    ----------
    columns : dict of str to str, optional
        Role (``track, t, frame, x, y, z``) → the file's column.
    scale : (3,) float, optional
        µm per unit of x, y, z (overrides the file's stated unit).
    time_scale : float, optional
        Minutes per unit of the time column, or per frame when there is no time column.
    allow_2d : bool
        Accept 2D tracks for a comparison with a 3D surface.
    """

    columns: dict[str, str] | None = None
    scale: tuple[float, float, float] | None = None
    time_scale: float | None = None
    allow_2d: bool = False


def parse_columns(text: str | Mapping[str, str] | None, where: str = "--columns") -> dict | None:
    """``"track=cell,t=time,x=X"`` (or a mapping) → ``{"track": "cell", …}``; None stays None."""
    if text is None or (isinstance(text, str) and not text.strip()):
        return None
    if isinstance(text, Mapping):
        items = [(str(k), str(v)) for k, v in text.items()]
    else:
        items = []
        for part in str(text).split(","):
            if "=" not in part:
                raise InputError(f"{where}: {part.strip()!r} is not ROLE=COLUMN (e.g. t=time)")
            k, v = part.split("=", 1)
            items.append((k, v))
    out: dict[str, str] = {}
    for k, v in items:
        role = _ROLE_ALIASES.get(k.strip().lower(), k.strip().lower())
        if role not in ROLES:
            raise InputError(f"{where}: unknown role {k.strip()!r}; roles are {list(ROLES)}")
        if not v.strip():
            raise InputError(f"{where}: no column named for role {role!r}")
        out[role] = v.strip()
    return out


def _positive(value: float, where: str) -> float:
    if not np.isfinite(value) or value <= 0:
        raise InputError(f"{where}: must be a positive number, got {value}")
    return float(value)


def parse_scale(value, where: str = "--scale") -> tuple[float, float, float] | None:
    """``0.5``, ``"0.5"`` or ``"0.5,0.5,2"`` (µm per unit of x, y, z) → a 3-tuple (None: None)."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    if isinstance(value, str):
        parts = value.split(",")
    elif isinstance(value, list | tuple):
        parts = list(value)
    else:
        parts = [value]
    try:
        nums = [float(p) for p in parts]
    except (TypeError, ValueError):
        raise InputError(f"{where}: {value!r} is not a number or three numbers x,y,z") from None
    if len(nums) not in (1, 3):
        raise InputError(f"{where}: give one number or three (x,y,z), got {len(nums)}")
    nums = [_positive(v, where) for v in nums]
    return (nums[0],) * 3 if len(nums) == 1 else (nums[0], nums[1], nums[2])


def parse_time_scale(value, where: str = "--time-scale") -> float | None:
    """Minutes per time unit as a positive float; None stays None."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: {value!r} is not a number") from None
    return _positive(v, where)


def _parse_bool(value, where: str) -> bool:
    if isinstance(value, bool):
        return value
    s = str(value).strip().lower()
    if s in ("", "0", "false", "no", "off"):
        return False
    if s in ("1", "true", "yes", "on"):
        return True
    raise InputError(f"{where}: {value!r} is not true or false")


def track_options(
    columns: str | Mapping | None = None,
    scale=None,
    time_scale=None,
    allow_2d=False,
    *,
    where: str = "tracks options",
    prefix: str = "",
) -> TrackOptions:
    """Options from command-line strings or a samples-table row.

    ``columns`` may name a YAML file (``.yaml``/``.yml``) holding ``columns`` (a mapping or
    a ``ROLE=COLUMN,…`` string) and optionally ``scale``, ``time_scale``, ``allow_2d``;
    explicit arguments override the file's values. Messages name ``where`` and the key
    (with ``prefix``, e.g. ``tracks_`` for the samples table's ``tracks_scale``).
    """
    base: dict = {}
    if isinstance(columns, str | os.PathLike) and str(columns).lower().endswith((".yaml", ".yml")):
        import yaml

        path = Path(columns)
        if not path.is_file():
            raise InputError(f"{path}: no such column-mapping file")
        try:
            base = yaml.safe_load(path.read_text()) or {}
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise InputError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
        if not isinstance(base, Mapping):
            raise InputError(f"{path}: expected a mapping with 'columns' (+ scale, time_scale)")
        unknown = set(base) - {"columns", "scale", "time_scale", "allow_2d"}
        if unknown:
            raise InputError(f"{path}: unknown keys {sorted(unknown)}")
        where, columns, prefix = str(path), base.get("columns"), ""
    scale = scale if scale not in (None, "") else base.get("scale")
    time_scale = time_scale if time_scale not in (None, "") else base.get("time_scale")
    return TrackOptions(
        columns=parse_columns(columns, f"{where}: {prefix}columns"),
        scale=parse_scale(scale, f"{where}: {prefix}scale"),
        time_scale=parse_time_scale(time_scale, f"{where}: {prefix}time_scale"),
        allow_2d=_parse_bool(allow_2d or base.get("allow_2d", False), f"{where}: {prefix}allow_2d"),
    )
