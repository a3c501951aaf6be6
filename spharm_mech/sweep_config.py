"""Parameter sweeps of the workflow: the ``sweep`` config section expanded into points.

Light (standard library only): the Snakefile expands the points at parse time. A sweep
names a base scenario and **axes**, each a list of values of one simulation key; the
points are the product of the axes, times the explicit ``points`` list when one is given
(each entry a mapping key → value, a bundle of values that go together)::

    sweep:
      stiffness:
        scenario: vf
        axes:
          material.thickness: [0.5, 2.0]
          stiffness_ratio: [5, 20]
          events.vf.band_cells: [4, 8]
        points:
          - {legacy_stiffness: false}
          - {legacy_stiffness: true}

Keys (:func:`apply_key`): a key of the ``simulation`` block (``stiffness_ratio``,
``legacy_stiffness``, ``gamma_steps``, ``lmax_fit`` ...), a nested one
(``material.thickness``, ``solver.max_time``), ``events`` (a whole list of events: a
different activity map per point) or ``events.<event name>.<key>`` (one parameter of one
event of the base scenario, e.g. ``events.vf.band_cells``).

A point's id is ``p`` + the first 10 hex digits of the SHA-1 of its values (sorted JSON):
it does not change when other axes gain or lose values, so a changed axis value reruns
only its points.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Mapping

#: Keys of an activity event (those of :class:`spharm_mech.activity.ActivityEvent`).
EVENT_KEYS = (
    "name",
    "kind",
    "genes",
    "hkb_decay",
    "repressor",
    "target_fraction",
    "band_cells",
    "nuclear_spacing",
    "gamma",
    "stiffness_ratio",
    "percentiles",
    "rescale",
    "edge",
)


class SweepConfigError(ValueError):
    """A sweep configuration problem; the message names the sweep and the key."""


def point_id(values: Mapping) -> str:
    """Stable id of a point from its axis values (``p`` + 10 hex digits)."""
    text = json.dumps(dict(values), sort_keys=True, separators=(",", ":"), default=str)
    return "p" + hashlib.sha1(text.encode()).hexdigest()[:10]


def apply_key(simulation: dict, key: str, value, where: str = "sweep") -> None:
    """Set one sweep key in a scenario's simulation config (in place).

    Raises :class:`SweepConfigError` for a key the config does not have.
    """
    parts = key.split(".")
    if parts[0] == "events":
        if len(parts) == 1:
            if not isinstance(value, list) or not value:
                raise SweepConfigError(f"{where}: events: each value must be a list of events")
            simulation["events"] = copy.deepcopy(value)
            return
        if len(parts) != 3:
            raise SweepConfigError(f"{where}: {key}: use events.<event name>.<event key>")
        name, param = parts[1], parts[2]
        if param not in EVENT_KEYS or param == "name":
            raise SweepConfigError(f"{where}: {key}: {param!r} is not an event key {EVENT_KEYS}")
        events = [e for e in simulation.get("events", []) if e.get("name") == name]
        if not events:
            names = [e.get("name") for e in simulation.get("events", [])]
            raise SweepConfigError(f"{where}: {key}: no event {name!r} (events: {names})")
        events[0][param] = copy.deepcopy(value)
        return
    node = simulation
    for i, part in enumerate(parts):
        if not isinstance(node, dict) or part not in node:
            known = sorted(k for k in node) if isinstance(node, dict) else []
            raise SweepConfigError(
                f"{where}: {key}: no simulation key {'.'.join(parts[: i + 1])!r}; known: {known}"
            )
        if i == len(parts) - 1:
            if isinstance(node[part], dict) and not isinstance(value, dict):
                raise SweepConfigError(f"{where}: {key}: is a section, name one of its keys")
            node[part] = copy.deepcopy(value)
        else:
            node = node[part]


def sweep_points(base: Mapping, spec: Mapping, name: str = "sweep") -> list[dict]:
    """The points of one sweep.

    Parameters
    ----------
    base : mapping
        The base scenario's full simulation config (``workflow_config.scenario_config``,
        every key present: the schema fills the defaults).
    spec : mapping
        The sweep's config: ``axes`` (key → list of values) and/or ``points`` (list of
        mappings key → value).
    name : str
        The sweep's name (for messages).

    Returns
    -------
    list of dict
        One per point, in axis order (the first axis varies slowest, explicit points
        slowest of all): ``id``, ``values`` (key → value, all keys of the point) and
        ``simulation`` (the full config of the point).
    """
    where = f"sweep.{name}"
    axes = dict(spec.get("axes") or {})
    bundles = list(spec.get("points") or [{}])
    if not axes and bundles == [{}]:
        raise SweepConfigError(f"{where}: give axes and/or points")
    for key, values in axes.items():
        if not isinstance(values, list) or not values:
            raise SweepConfigError(f"{where}: axes.{key}: must be a non-empty list of values")
    out, seen = [], {}
    for bundle in bundles:
        overlap = set(bundle) & set(axes)
        if overlap:
            raise SweepConfigError(f"{where}: points set {sorted(overlap)}, which are also axes")
        for combo in itertools.product(*axes.values()):
            values = {**bundle, **dict(zip(axes, combo, strict=True))}
            simulation = copy.deepcopy(dict(base))
            for key, value in values.items():
                apply_key(simulation, key, value, where)
            pid = point_id(values)
            if pid in seen:
                raise SweepConfigError(f"{where}: the point {values} is given twice")
            seen[pid] = values
            out.append({"id": pid, "values": values, "simulation": simulation})
    return out


def value_label(key: str, value) -> str:
    """A short table/figure label of an axis value (event lists: their names)."""
    if key == "events" and isinstance(value, list):
        return "+".join(str(e.get("name", "?")) for e in value)
    if isinstance(value, list | tuple):
        return "-".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
    return str(value)


__all__ = [
    "EVENT_KEYS",
    "SweepConfigError",
    "apply_key",
    "point_id",
    "sweep_points",
    "value_label",
]
