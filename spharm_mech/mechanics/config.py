"""Simulation configuration from plain data (YAML/JSON), validated with one-line errors.

One place for the defaults: :class:`~spharm_mech.mechanics.simulate.SimulationConfig`,
:class:`~spharm_mech.mechanics.solve.SolverSettings`,
:class:`~spharm_mech.mechanics.material.Material` and
:class:`~spharm_mech.activity.ActivityEvent`; this module only maps keys onto them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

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
    events_data = data.pop("events", None) or list(DEFAULT_EVENTS)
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
    config = _build(SimulationConfig, {**data, "material": material, "solver": solver}, where)
    events = [ActivityEvent.from_dict(e) for e in events_data]
    return config, events


def load_simulation_config(path: str | Path | None) -> tuple[SimulationConfig, list[ActivityEvent]]:
    """Read a YAML simulation config (None → defaults)."""
    if path is None:
        return simulation_from_dict({})
    import yaml

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such simulation config")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: invalid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: the config must be a mapping of keys")
    return simulation_from_dict(data, where=str(path))
