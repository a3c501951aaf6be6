"""The interactive 3D viewer: its data (checked against the shapes), the page, the script,
and the page rendered by a real browser (headless Chromium).

The browser tests need Debian's ``chromium`` (``apt-get install chromium``); without it
they skip with that reason. Rendering uses Chromium's software WebGL (SwiftShader).
"""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spharm_mech.surface.shape import SHShape

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None
)
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="headless Chromium absent (Debian: apt-get install chromium); "
    "the viewer's browser rendering is not checked",
)


def _embryo(lmax: int = 8) -> SHShape:
    from spharm_mech.synthetic.embryo import egg_outline, gene_patterns

    shape = SHShape(egg_outline(lmax))
    grid = shape.grid()
    pos = grid.synthesize(shape.coeffs)
    genes = gene_patterns(pos, (pos[..., 0].min(), pos[..., 0].max()))
    fields = {k: grid.analyze(genes[k]) for k in ("sna", "twi", "dl")}
    fields["activity_vf"] = fields["sna"].copy()
    return SHShape(shape.coeffs, fields)


def _deformed(shape: SHShape, amount: float) -> SHShape:
    """A ventral dent and an a-p stretch: displacement, normal motion and strain."""
    from spharm_mech.conventions import coefficient_index

    c = shape.coeffs.copy()
    c[coefficient_index(2, 0), 2] += amount  # flatter ventral side
    c[coefficient_index(1, 0), 0] *= 1.0 + 0.01 * amount
    c[coefficient_index(3, 1), 1] += 0.5 * amount  # some tangential (lateral) motion
    return SHShape(c, shape.fields)


@pytest.fixture(scope="module")
def shapes():
    ref = _embryo()
    return ref, {"γ = 2": _deformed(ref, 4.0), "γ = 20": _deformed(ref, 12.0)}


def _f32(text: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text), dtype="<f4")


def _page_data(path: Path) -> dict:
    html = path.read_text(encoding="utf-8")
    m = re.search(r'<script type="application/json" id="viewer-data">(.*?)</script>', html, re.S)
    assert m, "no embedded data"
    return json.loads(m.group(1))


# ------------------------------------------------------------------------------ data, page
def test_data_matches_the_shapes(shapes):
    from spharm_mech.analysis.strain import strain_at
    from spharm_mech.viewer import viewer_data

    ref, steps = shapes
    data = viewer_data(ref, steps, level=3, arrow_level=2)
    tri = ref.triangulate(3)
    assert data["n_vertices"] == len(tri.verts) == 642
    assert [f["label"] for f in data["frames"]] == ["undeformed", "γ = 2", "γ = 20"]
    names = [f["name"] for f in data["fields"]]
    assert names[0] == "activity_vf"
    assert {"sna", "twi", "dl", "displacement_magnitude", "ap_elongation"} <= set(names)
    faces = np.frombuffer(base64.b64decode(data["faces"]), dtype="<i4").reshape(-1, 3)
    assert np.array_equal(faces, tri.faces)
    assert np.allclose(_f32(data["material"]["sna"]), tri.point_fields["sna"], atol=1e-6)
    last = data["frames"][2]
    pos = steps["γ = 20"].positions(tri.theta, tri.phi)
    assert np.allclose(_f32(last["xyz"]).reshape(-1, 3), pos, atol=1e-4)
    u = pos - tri.verts
    mag = _f32(last["fields"]["displacement_magnitude"])
    assert np.allclose(mag, np.linalg.norm(u, axis=1), atol=1e-5) and mag.max() > 1.0
    n0 = ref.local_geometry_at(tri.theta, tri.phi)["normal"]
    assert np.allclose(
        _f32(last["fields"]["displacement_normal"]), np.einsum("ij,ij->i", u, n0), atol=1e-5
    )
    elong = strain_at(ref, steps["γ = 20"], tri.theta, tri.phi).ap_anisotropy()[1]
    assert np.allclose(_f32(last["fields"]["ap_elongation"]), np.nan_to_num(elong, nan=1.0))
    first = data["frames"][0]
    assert np.allclose(_f32(first["fields"]["displacement_magnitude"]), 0.0)
    assert np.allclose(_f32(first["fields"]["ap_elongation"]), 1.0)
    # arrows: tail/tip pairs at the first 162 vertices (icosphere level 2), tips on the
    # (lifted) deformed surface, flow tangential to it, one magnification for all frames
    arrows = _f32(last["arrows"]["displacement"]).reshape(-1, 6)
    assert arrows.shape == (162, 6) and data["n_arrows"] == 162
    scale = data["arrow_scale"]["displacement"]
    assert np.allclose(arrows[:, 3:] - arrows[:, :3], scale * u[: len(arrows)], atol=1e-3)
    flow = _f32(last["arrows"]["flow"]).reshape(-1, 6)
    n = steps["γ = 20"].local_geometry_at(tri.theta, tri.phi)["normal"][: len(flow)]
    t = flow[:, 3:] - flow[:, :3]
    assert np.abs(np.einsum("ij,ij->i", t, n)).max() < 1e-3 * np.abs(t).max()
    # colour ranges span every frame; diverging fields are centred
    meta = {f["name"]: f for f in data["fields"]}
    assert meta["displacement_magnitude"]["cmax"] == pytest.approx(mag.max(), rel=1e-6)
    d = meta["displacement_normal"]
    assert d["cmin"] == pytest.approx(-d["cmax"]) and meta["activity_vf"]["cmin"] == 0.0


def test_fields_are_chosen_and_checked(shapes):
    from spharm_mech.viewer import viewer_data

    ref, steps = shapes
    data = viewer_data(ref, steps, level=2, fields=["dl", "area_ratio"])
    assert [f["name"] for f in data["fields"]] == ["dl", "area_ratio"]
    assert list(data["material"]) == ["dl"] and list(data["frames"][1]["fields"]) == ["area_ratio"]
    with pytest.raises(KeyError, match="no field 'nope'"):
        viewer_data(ref, steps, level=2, fields=["nope"])
    only = viewer_data(ref, {}, level=2)  # no steps: the shape and its fields
    assert len(only["frames"]) == 1 and "displacement_magnitude" not in only["material"]


def test_page_is_self_contained(shapes, tmp_path):
    from spharm_mech.viewer import write_viewer

    ref, steps = shapes
    path = write_viewer(ref, steps, tmp_path / "sub" / "viewer.html", level=3, title="t </b>")
    html = path.read_text(encoding="utf-8")
    assert 3_000_000 < len(html) < 8_000_000  # plotly.js (~4.6 MB) is inline
    assert not re.search(r"<script[^>]+src=", html) and "<link" not in html
    assert "t &lt;/b&gt;" in html and "Plotly.react" in html
    assert _page_data(path)["title"] == "t </b>"
    assert not list(tmp_path.glob("sub/*.tmp"))
    # deterministic: the same input gives the same bytes
    again = write_viewer(ref, steps, tmp_path / "again.html", level=3, title="t </b>")
    assert again.read_bytes() == path.read_bytes()


def test_script_by_hand(shapes, tmp_path):
    from spharm_mech.io.shp3 import write_shp3

    ref, steps = shapes
    write_shp3(ref, tmp_path / "activity.shp3")
    paths = []
    for i, (gamma, shape) in enumerate(zip(("2", "20"), steps.values(), strict=True)):
        p = tmp_path / f"step{i:02d}_gamma{gamma}" / "shape.shp3"
        p.parent.mkdir()
        write_shp3(shape, p)
        paths.append(str(p))
    script = ROOT / "workflow" / "scripts" / "viewer.py"
    out = tmp_path / "viewer.html"
    res = subprocess.run(
        [sys.executable, script, tmp_path / "activity.shp3", *paths, "-o", out, "--level", "2"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    data = _page_data(out)
    assert [f["label"] for f in data["frames"]] == [
        "undeformed",
        "γ = 2 (step 0)",
        "γ = 20 (step 1)",
    ]
    assert data["n_vertices"] == 162


# ------------------------------------------------------------------------------ browser
def screenshot(url: str, png: Path, tmp: Path, size=(1000, 800)) -> Path:
    """Headless Chromium: render ``url`` to ``png`` (software WebGL, no network)."""
    profile = tmp / f"profile-{png.stem}"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",  # software WebGL without the deprecated fallback
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        f"--screenshot={png}",
        f"--window-size={size[0]},{size[1]}",
        "--virtual-time-budget=5000",
        url,
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and png.is_file(), res.stderr[-3000:]
    return png


def _pixels(png: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    return mpimg.imread(png)[..., :3]


def _mesh_fraction(img: np.ndarray) -> float:
    """Fraction of non-white pixels in the central box (the mesh, not the toolbar)."""
    h, w = img.shape[:2]
    centre = img[int(0.3 * h) : int(0.65 * h), int(0.25 * w) : int(0.75 * w)]
    return float((centre.min(axis=-1) < 0.9).mean())


@pytest.fixture(scope="module")
def page(shapes, tmp_path_factory):
    from spharm_mech.viewer import write_viewer

    ref, steps = shapes
    return write_viewer(ref, steps, tmp_path_factory.mktemp("viewer") / "viewer.html", level=4)


@needs_chromium
def test_browser_renders_the_mesh(page, tmp_path):
    url = page.resolve().as_uri()
    a = _pixels(screenshot(url + "#field=sna&step=0", tmp_path / "sna.png", tmp_path))
    b = _pixels(
        screenshot(
            url + "#field=displacement_magnitude&step=2&arrows=displacement",
            tmp_path / "disp.png",
            tmp_path,
        )
    )
    assert a.shape == b.shape == (800, 1000, 3)
    for img in (a, b):
        assert _mesh_fraction(img) > 0.5  # the embryo fills the centre: WebGL drew it
        # coloured (not a grey "WebGL unavailable" page): saturated pixels in the centre
        centre = img[240:520, 250:750]
        assert (centre.max(axis=-1) - centre.min(axis=-1) > 0.2).mean() > 0.3
    # two colourings (and shapes) give different images
    assert np.abs(a - b).mean() > 0.02
    # the sna colouring is viridis: yellow (high) ventrally, dark purple (low) dorsally
    yellow = (a[..., 0] > 0.7) & (a[..., 1] > 0.7) & (a[..., 2] < 0.4)
    assert yellow[240:520].mean() > 0.02
