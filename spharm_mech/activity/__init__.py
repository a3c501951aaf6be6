"""Activity maps from gene fields (Supplementary Note 8); how they are built: :mod:`.maps`.

Modules: events (:class:`ActivityEvent` and its defaults), signals (gene normalisation and
product), thresholds (ε for a target area), band (the dorsal band's width rule), maps
(:func:`activity_map`, :func:`apply_activity`). The public names of all of them are here.
"""

from spharm_mech.activity.band import ap_axis, band_length, band_threshold
from spharm_mech.activity.events import (
    DEFAULT_GENES,
    DEFAULT_NUCLEAR_SPACING,
    DEFAULT_TARGET_FRACTION,
    KINDS,
    ActivityEvent,
    cephalic_furrow_event,
    hexagonal_spacing,
    mesoderm_event,
    ventral_furrow_event,
)
from spharm_mech.activity.maps import ActivityResult, activity_map, apply_activity
from spharm_mech.activity.signals import (
    EXPONENT_FLOOR,
    event_signal,
    find_gene_field,
    normalise_values,
    sh_field_range,
    weighted_percentile,
)
from spharm_mech.activity.thresholds import edge_widths, indicator, threshold_for_area

__all__ = [
    "DEFAULT_GENES",
    "DEFAULT_NUCLEAR_SPACING",
    "DEFAULT_TARGET_FRACTION",
    "EXPONENT_FLOOR",
    "KINDS",
    "ActivityEvent",
    "ActivityResult",
    "activity_map",
    "ap_axis",
    "apply_activity",
    "band_length",
    "band_threshold",
    "cephalic_furrow_event",
    "edge_widths",
    "event_signal",
    "find_gene_field",
    "hexagonal_spacing",
    "indicator",
    "mesoderm_event",
    "normalise_values",
    "sh_field_range",
    "threshold_for_area",
    "ventral_furrow_event",
    "weighted_percentile",
]
