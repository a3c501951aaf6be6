"""The viewer's data (per-vertex arrays of every frame) and its HTML page.

Frames are the reference (undeformed) shape followed by each γ step, all
triangulated at the same parameter angles (θ, φ) of an icosphere, so vertex
``i`` is the same material point in every frame. Per frame:

* positions (µm);
* ``displacement_magnitude`` ``|u|`` and ``displacement_normal`` ``u·n̄`` (µm,
  along the undeformed outward normal, negative = inward), with
  ``u = S(θ, φ) − S̄(θ, φ)`` as in the VTK export;
* ``ap_elongation`` ``w_ap / w_⊥`` of initially round cells and ``area_ratio``
  ``λ1 λ2`` (:mod:`spharm_mech.analysis.strain`; 1 in the undeformed frame;
  the anisotropy is undefined near the a-p poles and shown there as 1);
* ``mean_curvature`` (1/µm) of the frame's surface;
* arrows at the vertices of a coarser icosphere (the first vertices of the
  fine one): the tangential part of ``u`` ("flow") or ``u`` itself, both drawn
  ending at the deformed point, slightly lifted off the surface, magnified by
  one factor shared by all frames.

Gene and activity fields are material (the same in every frame) and come from
the reference shape. Arrays are embedded as little-endian float32 in base64.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.surface.shape import SHShape

#: Derived per-frame fields: name -> (label, units, colour map, diverging centre or None).
DERIVED_FIELDS: dict[str, tuple[str, str, str, float | None]] = {
    "displacement_magnitude": ("displacement |u|", "µm", "magma", None),
    "displacement_normal": ("normal displacement u·n (− inward)", "µm", "diverging", 0.0),
    "ap_elongation": ("a-p anisotropy w_ap / w_⊥", "ratio", "diverging", 1.0),
    "area_ratio": ("area ratio λ1 λ2", "ratio", "diverging", 1.0),
    "mean_curvature": ("mean curvature H", "1/µm", "diverging", None),
}

#: Fraction of the embryo's largest extent that the longest arrow reaches.
ARROW_FRACTION = 0.1
#: Arrows are lifted off the surface by this fraction of the extent.
ARROW_LIFT = 0.004


def _b64(values: NDArray, dtype: str = "<f4") -> str:
    return base64.b64encode(np.ascontiguousarray(values, dtype=dtype).tobytes()).decode("ascii")


def _colorscale(name: str, n: int = 11) -> list[list]:
    if name == "diverging":  # blue (low) - white - red (high)
        return [[0.0, "#2166ac"], [0.25, "#92c5de"], [0.5, "#f7f7f7"], [0.75, "#f4a582"],
                [1.0, "#b2182b"]]  # fmt: skip
    from matplotlib import colormaps

    cmap = colormaps[name]
    out = []
    for i in range(n):
        r, g, b, _ = cmap(i / (n - 1))
        out.append(
            [round(i / (n - 1), 4), f"rgb({round(r * 255)},{round(g * 255)},{round(b * 255)})"]
        )
    return out


def _nice(x: float) -> float:
    """The largest of 1, 2, 5 × 10^k not above ``x`` (x > 0)."""
    k = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0**k <= x:
            return m * 10.0**k
    return 10.0**k


def _range(values: Sequence[NDArray], centre: float | None) -> tuple[float, float]:
    allv = np.concatenate([np.ravel(v) for v in values])
    allv = allv[np.isfinite(allv)]
    if allv.size == 0:
        return 0.0, 1.0
    lo, hi = float(allv.min()), float(allv.max())
    if centre is not None:
        half = max(abs(hi - centre), abs(centre - lo))
        half = half if half > 1e-12 else (abs(centre) * 0.01 or 1e-3)
        return centre - half, centre + half
    if hi - lo < 1e-12:
        return lo - 0.5, hi + 0.5
    return lo, hi


def viewer_data(
    reference_shape: SHShape,
    step_shapes: Mapping[str, SHShape],
    *,
    level: int = 4,
    fields: Sequence[str] | None = None,
    arrow_level: int = 3,
    reference_label: str = "undeformed",
    title: str = "",
) -> dict:
    """Everything the page shows, as a JSON-able dict (arrays base64 float32).

    Parameters
    ----------
    reference_shape : SHShape
        The undeformed shape the steps started from, with its gene/activity fields.
    step_shapes : mapping of label to SHShape
        The γ steps in order (e.g. ``{"γ = 2": shape, ...}``).
    level : int
        Icosphere level of the mesh (4: 2,562 vertices).
    fields : sequence of str, optional
        Colourings offered, in order: names of the reference's fields and/or of
        :data:`DERIVED_FIELDS`. Default: the activity maps, the displacement and
        strain fields, the other fields of the reference, the mean curvature.
    arrow_level : int
        Arrows sit at the vertices of this coarser icosphere (3: 642 points).
    """
    from spharm_mech.analysis.strain import strain_at

    if reference_label in step_shapes:
        raise ValueError(f"step label {reference_label!r} is the reference's")
    tri = reference_shape.triangulate(level)
    theta, phi = tri.theta, tri.phi
    ref_local = reference_shape.local_geometry_at(theta, phi)
    n0 = ref_local["normal"]
    n_arrows = 10 * 4 ** min(max(arrow_level, 0), level) + 2
    extent = float(np.ptp(tri.verts, axis=0).max())

    material = dict(tri.point_fields)
    if fields is None:
        activity = [f for f in material if f.startswith("activity")]
        genes = [f for f in material if f not in activity]
        derived = ["displacement_magnitude", "displacement_normal", "ap_elongation", "area_ratio"]
        fields = [*activity, *(derived if step_shapes else []), *genes, "mean_curvature"]
    for name in fields:
        if name not in material and name not in DERIVED_FIELDS:
            raise KeyError(
                f"viewer: no field {name!r}; fields are {sorted(material)} "
                f"and derived {sorted(DERIVED_FIELDS)}"
            )
    fields = list(dict.fromkeys(fields))
    derived_names = [f for f in fields if f in DERIVED_FIELDS and f not in material]

    frames = []
    per_frame: dict[str, list[NDArray]] = {name: [] for name in derived_names}
    vectors: dict[str, list[NDArray]] = {"flow": [], "displacement": []}
    bases = []
    for label, shape in [(reference_label, reference_shape), *step_shapes.items()]:
        pos = tri.verts if shape is reference_shape else shape.positions(theta, phi)
        u = pos - tri.verts
        local = ref_local if shape is reference_shape else shape.local_geometry_at(theta, phi)
        values = {}
        strain = None
        for name in derived_names:
            if name == "displacement_magnitude":
                values[name] = np.linalg.norm(u, axis=1)
            elif name == "displacement_normal":
                values[name] = np.einsum("ij,ij->i", u, n0)
            elif name == "mean_curvature":
                values[name] = local["mean_curvature"]
            elif shape is reference_shape:
                values[name] = np.ones(len(theta))
            else:
                strain = strain or strain_at(reference_shape, shape, theta, phi)
                if name == "ap_elongation":
                    values[name] = np.nan_to_num(strain.ap_anisotropy()[1], nan=1.0)
                else:
                    values[name] = strain.area_ratio
        for name, v in values.items():
            per_frame[name].append(v)
        a = slice(0, n_arrows)
        n = local["normal"][a]
        ua = u[a]
        vectors["displacement"].append(ua)
        vectors["flow"].append(ua - np.einsum("ij,ij->i", ua, n)[:, None] * n)
        bases.append(pos[a] + ARROW_LIFT * extent * n)
        frames.append({"label": label, "xyz": pos, "fields": values})

    scales = {}
    for kind, vs in vectors.items():  # one magnification per kind, shared by all frames
        longest = max((float(np.linalg.norm(v, axis=1).max()) for v in vs), default=0.0)
        scales[kind] = _nice(ARROW_FRACTION * extent / longest) if longest > 1e-9 else 1.0
    out_frames = []
    for i, frame in enumerate(frames):
        arrows = {}
        for kind, vs in vectors.items():
            tip = bases[i]
            tail = tip - scales[kind] * vs[i]
            arrows[kind] = _b64(np.hstack([tail, tip]))
        out_frames.append(
            {
                "label": frame["label"],
                "xyz": _b64(frame["xyz"]),
                "fields": {k: _b64(v) for k, v in frame["fields"].items()},
                "arrows": arrows,
                "max_displacement": float(np.linalg.norm(frame["xyz"] - tri.verts, axis=1).max()),
            }
        )

    meta = []
    for name in fields:
        if name in material:
            label, units = name, "activity (0–1)" if name.startswith("activity") else "a.u."
            cmap, centre = ("inferno" if name.startswith("activity") else "viridis"), None
            lo, hi = (0.0, 1.0) if name.startswith("activity") else _range([material[name]], None)
        else:
            label, units, cmap, centre = DERIVED_FIELDS[name]
            if name == "mean_curvature":
                lo, hi = _range(per_frame[name], None)
            else:
                lo, hi = _range(per_frame[name], centre)
        meta.append(
            {
                "name": name,
                "label": label,
                "units": units,
                "colorscale": _colorscale(cmap),
                "cmin": lo,
                "cmax": hi,
                "per_frame": name not in material,
            }
        )
    return {
        "title": title,
        "n_vertices": int(len(theta)),
        "n_arrows": int(n_arrows),
        "faces": _b64(tri.faces, "<i4"),
        "material": {k: _b64(material[k]) for k in fields if k in material},
        "fields": meta,
        "frames": out_frames,
        "arrow_scale": scales,
        "extent": extent,
    }


def plotly_js() -> str:
    """The plotly.js bundle shipped with the ``plotly`` package (embedded inline)."""
    try:
        from plotly.offline import get_plotlyjs
    except ImportError as exc:  # pragma: no cover - plotly is a dependency
        raise ImportError("the viewer needs the 'plotly' package (pip install plotly)") from exc
    return get_plotlyjs()


def render_html(data: Mapping) -> str:
    """The self-contained page for :func:`viewer_data`'s output."""
    payload = json.dumps(data, separators=(",", ":"), ensure_ascii=False).replace("</", "<\\/")
    js = plotly_js()
    if "</script" in js.lower():  # pragma: no cover - would end the inline script early
        js = js.replace("</script", "<\\/script").replace("</SCRIPT", "<\\/SCRIPT")
    title = html.escape(data.get("title") or "spharm-mech viewer")
    return (
        _TEMPLATE.replace("@@TITLE@@", title)
        .replace("@@PLOTLYJS@@", js)
        .replace("@@DATA@@", payload)
        .replace("@@APP@@", _APP)
    )


def write_viewer(
    reference_shape: SHShape,
    step_shapes: Mapping[str, SHShape],
    path: str | os.PathLike,
    *,
    level: int = 4,
    fields: Sequence[str] | None = None,
    arrow_level: int = 3,
    title: str = "",
) -> Path:
    """Write the interactive viewer page; see :func:`viewer_data` for the arguments.

    Open the page in a browser (file://, no server). Controls: colouring
    (dropdown), γ step (slider; 0 = undeformed), arrows (tangential flow, full
    displacement or off). The page also reads ``#field=NAME&step=I&arrows=KIND``
    from its address, for links and screenshots.
    """
    data = viewer_data(
        reference_shape, step_shapes, level=level, fields=fields, arrow_level=arrow_level,
        title=title,
    )  # fmt: skip
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(render_html(data), encoding="utf-8")
    os.replace(tmp, path)
    return path


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>@@TITLE@@</title>
<style>
  html, body { margin: 0; height: 100%; font-family: sans-serif; font-size: 14px; }
  #bar { display: flex; flex-wrap: wrap; gap: 1.2em; align-items: center;
         padding: 6px 10px; background: #f3f3f3; border-bottom: 1px solid #ccc; }
  #bar h1 { font-size: 15px; margin: 0; }
  #bar label { display: flex; gap: .4em; align-items: center; }
  #step { width: 14em; }
  #info { color: #555; }
  #plot { position: absolute; top: 44px; bottom: 0; left: 0; right: 0; }
  #nogl { display: none; padding: 2em; color: #a00; }
</style>
<script type="text/javascript">@@PLOTLYJS@@</script>
</head>
<body>
<div id="bar">
  <h1>@@TITLE@@</h1>
  <label>colour <select id="field"></select></label>
  <label>step <input type="range" id="step" min="0" max="0" step="1" value="0">
    <span id="steplabel"></span></label>
  <label>arrows <select id="arrows">
    <option value="flow">tangential flow</option>
    <option value="displacement">displacement</option>
    <option value="off">off</option>
  </select></label>
  <span id="info"></span>
</div>
<div id="plot"></div>
<div id="nogl">This viewer needs WebGL.</div>
<script type="application/json" id="viewer-data">@@DATA@@</script>
<script type="text/javascript">@@APP@@</script>
</body>
</html>
"""

_APP = r"""
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("viewer-data").textContent);
  function bytes(b64) {
    var s = atob(b64), u = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return u.buffer;
  }
  function f32(b64) { return Array.from(new Float32Array(bytes(b64))); }
  var faces = new Int32Array(bytes(D.faces));
  var I = [], J = [], K = [];
  for (var f = 0; f < faces.length; f += 3) {
    I.push(faces[f]); J.push(faces[f + 1]); K.push(faces[f + 2]);
  }
  var material = {};
  Object.keys(D.material).forEach(function (k) { material[k] = f32(D.material[k]); });
  var frames = D.frames.map(function (fr) {
    var xyz = f32(fr.xyz), x = [], y = [], z = [];
    for (var i = 0; i < xyz.length; i += 3) {
      x.push(xyz[i]); y.push(xyz[i + 1]); z.push(xyz[i + 2]);
    }
    var fields = {};
    Object.keys(fr.fields).forEach(function (k) { fields[k] = f32(fr.fields[k]); });
    var arrows = {};
    Object.keys(fr.arrows).forEach(function (k) { arrows[k] = f32(fr.arrows[k]); });
    return { label: fr.label, x: x, y: y, z: z, fields: fields, arrows: arrows,
             maxd: fr.max_displacement };
  });
  var meta = {};
  D.fields.forEach(function (m) { meta[m.name] = m; });

  var fieldSel = document.getElementById("field"), stepIn = document.getElementById("step");
  var arrowSel = document.getElementById("arrows");
  D.fields.forEach(function (m) {
    var o = document.createElement("option");
    o.value = m.name; o.textContent = m.label; fieldSel.appendChild(o);
  });
  stepIn.max = String(frames.length - 1);

  // initial state: last step, the first field, tangential flow; overridden by #field=..&step=..
  var state = { field: D.fields.length ? D.fields[0].name : null, step: frames.length - 1,
                arrows: "flow" };
  if (meta.displacement_magnitude && frames.length > 1) state.field = "displacement_magnitude";
  (location.hash || "").replace(/^#/, "").split("&").forEach(function (kv) {
    var p = kv.split("="), k = decodeURIComponent(p[0] || ""), v = decodeURIComponent(p[1] || "");
    if (k === "field" && meta[v]) state.field = v;
    if (k === "step" && /^\d+$/.test(v) && +v < frames.length) state.step = +v;
    if (k === "arrows" && /^(flow|displacement|off)$/.test(v)) state.arrows = v;
  });

  function arrowTraces(fr) {
    var a = fr.arrows[state.arrows] || [], lx = [], ly = [], lz = [];
    var cx = [], cy = [], cz = [], cu = [], cv = [], cw = [];
    for (var i = 0; i < a.length; i += 6) {
      var dx = a[i + 3] - a[i], dy = a[i + 4] - a[i + 1], dz = a[i + 5] - a[i + 2];
      var len = Math.sqrt(dx * dx + dy * dy + dz * dz);
      if (len < 1e-4 * D.extent) continue;
      lx.push(a[i], a[i + 3], null);
      ly.push(a[i + 1], a[i + 4], null);
      lz.push(a[i + 2], a[i + 5], null);
      var h = 0.35;
      cx.push(a[i + 3]); cy.push(a[i + 4]); cz.push(a[i + 5]);
      cu.push(h * dx); cv.push(h * dy); cw.push(h * dz);
    }
    var show = state.arrows !== "off" && lx.length > 0;
    return [
      { type: "scatter3d", mode: "lines", x: lx, y: ly, z: lz, visible: show,
        line: { color: "#111", width: 3 }, hoverinfo: "skip", showlegend: false },
      { type: "cone", x: cx, y: cy, z: cz, u: cu, v: cv, w: cw, anchor: "tip",
        sizemode: "raw", sizeref: 1, visible: show && cx.length > 0, showscale: false,
        colorscale: [[0, "#111"], [1, "#111"]], hoverinfo: "skip", showlegend: false }
    ];
  }

  function traces() {
    var fr = frames[state.step], m = meta[state.field];
    var values = m ? (m.per_frame ? fr.fields[m.name] : material[m.name]) : null;
    var mesh = {
      type: "mesh3d", x: fr.x, y: fr.y, z: fr.z, i: I, j: J, k: K,
      intensity: values, intensitymode: "vertex", colorscale: m ? m.colorscale : undefined,
      cmin: m ? m.cmin : undefined, cmax: m ? m.cmax : undefined, color: m ? undefined : "#ccc",
      colorbar: m ? { title: { text: m.units, side: "right" }, len: 0.75 } : undefined,
      flatshading: false, name: m ? m.label : "",
      lighting: { ambient: 0.55, diffuse: 0.7, specular: 0.15, roughness: 0.6, fresnel: 0.1 },
      lightposition: { x: 1000, y: -3000, z: 2000 },
      hovertemplate: "%{intensity:.4g} " + (m ? m.units : "") + "<extra></extra>"
    };
    return [mesh].concat(arrowTraces(fr));
  }

  var layout = {
    margin: { l: 0, r: 0, t: 30, b: 0 }, uirevision: "keep", showlegend: false,
    paper_bgcolor: "#ffffff",
    scene: {
      aspectmode: "data",
      xaxis: { visible: false }, yaxis: { visible: false }, zaxis: { visible: false },
      camera: { eye: { x: 0.25, y: -1.0, z: -1.25 }, up: { x: 0, y: 0, z: 1 } }
    }
  };
  var plot = document.getElementById("plot");

  function update() {
    var fr = frames[state.step], m = meta[state.field];
    fieldSel.value = state.field; stepIn.value = String(state.step); arrowSel.value = state.arrows;
    document.getElementById("steplabel").textContent = fr.label;
    document.getElementById("info").textContent =
      "max |u| " + fr.maxd.toPrecision(3) + " µm" +
      (state.arrows !== "off" ? " · arrows ×" + D.arrow_scale[state.arrows] : "") +
      " · " + D.n_vertices + " vertices";
    layout.title = { text: (m ? m.label : "") + " — " + fr.label, x: 0.5, font: { size: 14 } };
    return Plotly.react(plot, traces(), layout, { responsive: true, displaylogo: false })
      .then(function () {
        document.body.setAttribute("data-rendered", state.field + "@" + state.step);
      });
  }

  fieldSel.addEventListener("change", function () { state.field = fieldSel.value; update(); });
  stepIn.addEventListener("input", function () { state.step = +stepIn.value; update(); });
  arrowSel.addEventListener("change", function () { state.arrows = arrowSel.value; update(); });
  window.spharmViewer = { state: state, update: update, frames: frames, fields: D.fields };
  update().catch(function (e) {
    document.getElementById("nogl").style.display = "block";
    document.getElementById("nogl").textContent = "viewer: " + e;
  });
})();
"""
