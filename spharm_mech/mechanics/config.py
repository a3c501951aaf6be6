"""Simulation configuration from plain data (YAML/JSON), validated with one-line errors.

One place for the defaults: :class:`~spharm_mech.mechanics.simulate.SimulationConfig`,
:class:`~spharm_mech.mechanics.solve.SolverSettings`,
:class:`~spharm_mech.mechanics.material.Material` and
:class:`~spharm_mech.activity.ActivityEvent`; this module only maps keys onto them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from spharm_mech.activity import ActivityEvent
from spharm_mech.errors import InputError
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.simulate import SimulationConfig
from spharm_mech.mechanics.solve import SolverSettings

#: Default events when a config names none: the paper's VFI map (dl × exp(−hkb), 8 cells).
DEFAULT_EVENTS = ({"name": "vf", "kind": "dorsal_band"},)


def _build(cls, data: Mapping, where: str):
    known = {f.name for f in dataclasses.fields(cls) if not f.name.startswith("_")}
    unknown = set(data) - known
    if unknown:
        raise InputError(f"{where}: unknown keys {sorted(unknown)}; known keys {sorted(known)}")
    # a switch given as "maybe" or 1 would pass as truthy: refuse anything but a boolean
    flags = {f.name for f in dataclasses.fields(cls) if f.type in ("bool", bool)}
    for key in sorted(flags & set(data)):
        if not isinstance(data[key], bool | np.bool_):
            raise InputError(f"{where}: {key} must be true or false, got {data[key]!r}")
    try:
        return cls(**dict(data))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {exc}") from None


def simulation_from_dict(
    data: Mapping | None, where: str = "simulation config"
) -> tuple[SimulationConfig, list[ActivityEvent]]:
    """``SimulationConfig`` and activity events from a mapping.

    Keys: those of :class:`SimulationConfig`, with ``material`` and ``solver`` as
    nested mappings and ``events`` as a list of :class:`ActivityEvent` mappings.
    """
    data = dict(data or {})
    events_data = data.pop("events", None)
    if events_data is None:  # key absent (or null): the paper's default event
        events_data = list(DEFAULT_EVENTS)
    elif not isinstance(events_data, list | tuple) or not events_data:
        # as the workflow schema: an empty list must not silently run the default event
        raise InputError(
            f"{where}: events must be a non-empty list of events (omit the key for the "
            f"default dorsal-band event), got {events_data!r}"
        )
    material = _build(Material, data.pop("material", {}) or {}, f"{where}: material")
    solver = _build(SolverSettings, data.pop("solver", {}) or {}, f"{where}: solver")
    if "gamma_steps" in data:
        try:
            if not isinstance(data["gamma_steps"], list | tuple):
                raise TypeError  # a string would iterate into single digits
            data["gamma_steps"] = tuple(float(g) for g in data["gamma_steps"])
        except (TypeError, ValueError):
            raise InputError(
                f"{where}: gamma_steps must be a list of numbers, got {data['gamma_steps']!r}"
            ) from None
    _check_values(data, _CONFIG_RULES, where)
    config = _build(SimulationConfig, {**data, "material": material, "solver": solver}, where)
    _check_values(dataclasses.asdict(material), {}, f"{where}: material")
    _check_values(dataclasses.asdict(solver), _SOLVER_RULES, f"{where}: solver")
    events = []
    for i, e in enumerate(events_data):
        if isinstance(e, Mapping):
            _check_values(e, {}, f"{where}: events[{i}]")
        events.append(ActivityEvent.from_dict(e))
    graded = [e.name for e in events if e.kind == "gradient"]
    if graded and config.activity_edge == "mixture":
        # the mixture reads a fractional node as covered area; a gradient's value is a level
        raise InputError(
            f"{where}: activity_edge 'mixture' reads fractional activity as covered area, "
            f"but event {graded[0]!r} is a gradient (a level): set activity_edge: linear"
        )
    return config, events


#: Range rules of the keys (those of workflow/schemas/config.schema.yaml): kind, bound.
#: "gt"/"ge": a number > or >= the bound; "int": an integer >= the bound; a "?": or null.
_CONFIG_RULES: dict[str, tuple[str, float]] = {
    "gamma_steps": ("gt", 0.0),
    "stiffness_ratio": ("gt", 0.0),
    "stretch_ratio": ("gt", 0.0),
    "membrane_gap": ("ge", 0.0),
    "lmax_fit": ("int?", 1),
    "intersection_level": ("int", 2),
    "membrane_level": ("int", 2),
    "volume_tolerance": ("gt", 0.0),
    "membrane_tolerance": ("ge", 0.0),
    "contact_distance": ("gt?", 0.0),
    "bisection_steps": ("int", 0),
    "oversampling": ("gt?", 1.0),
    "quadrature_tolerance": ("gt", 0.0),
    "gauss_tolerance": ("gt", 0.0),
}
_SOLVER_RULES: dict[str, tuple[str, float]] = {
    "ftol_rel": ("gt", 0.0),
    "xtol_rel": ("gt", 0.0),
    "volume_tolerance": ("gt", 0.0),
    "max_evaluations": ("int", 1),
    "max_time": ("gt", 0.0),
    "progress_interval": ("ge", 0.0),
    "restarts": ("int", 0),
    "memory": ("int", 1),
}
#: NLopt local methods the solver supports (SolverSettings.algorithm).
ALGORITHMS = ("LD_LBFGS", "LD_MMA", "LD_CCSAQ", "LN_SBPLX")


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _non_finite(value, key: str):
    """The first (key path, value) in a nested value that is a NaN or infinite number."""
    if _is_number(value) and not math.isfinite(value):
        return key, value
    if isinstance(value, Mapping):
        items = ((f"{key}.{k}", v) for k, v in value.items())
    elif isinstance(value, list | tuple):
        items = ((f"{key}[{i}]", v) for i, v in enumerate(value))
    else:
        return None
    for sub_key, sub in items:
        found = _non_finite(sub, sub_key)
        if found:
            return found
    return None


def _check_values(data: Mapping, rules: Mapping[str, tuple[str, float]], where: str) -> None:
    """One-line InputError for a NaN/inf anywhere, an out-of-range key, an unknown algorithm.

    NaN compares false with everything, so the dataclasses' own range checks let it
    through and it surfaces as a solver failure much later; refuse it here.
    """
    for key, value in data.items():
        found = _non_finite(value, str(key))
        if found:
            raise InputError(f"{where}: {found[0]} must be a finite number, got {found[1]!r}")
        if key == "algorithm" and value not in ALGORITHMS:
            raise InputError(f"{where}: algorithm {value!r} is not one of {', '.join(ALGORITHMS)}")
        if key not in rules:
            continue
        kind, bound = rules[key]
        if kind.endswith("?") and value is None:
            continue
        values = value if isinstance(value, list | tuple) else [value]
        for v in values:
            if kind.startswith("int"):
                ok = isinstance(v, int) and not isinstance(v, bool) and v >= bound
                need = f"an integer >= {bound}"
            else:
                strict = kind.startswith("gt")
                ok = _is_number(v) and (v > bound if strict else v >= bound)
                need = f"a number {'>' if strict else '>='} {bound:g}"
            if not ok:
                raise InputError(f"{where}: {key} must be {need}, got {value!r}")


def load_simulation_config(path: str | Path | None) -> tuple[SimulationConfig, list[ActivityEvent]]:
    """Read a YAML simulation config (None → defaults)."""
    if path is None:
        return simulation_from_dict({})
    import yaml

    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a directory, not a simulation config (YAML)")
    if not path.is_file():
        raise InputError(f"{path}: no such simulation config")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: invalid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: the config must be a mapping of keys")
    return simulation_from_dict(data, where=str(path))
