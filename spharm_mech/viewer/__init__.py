"""Interactive 3D viewer: one self-contained HTML page per simulated scenario.

:func:`write_viewer` writes a page (plotly.js embedded inline: no server, no
network) showing the embryo mesh coloured by any gene or activity field, the
displacement magnitude, its normal component, the a-p anisotropy of initially
round cells or the area ratio, with a slider over the γ steps (the undeformed
shape first) and flow arrows at a subsample of vertices.
"""

from spharm_mech.viewer.page import DERIVED_FIELDS, viewer_data, write_viewer

__all__ = ["DERIVED_FIELDS", "viewer_data", "write_viewer"]
