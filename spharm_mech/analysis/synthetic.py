"""Synthetic tracked and segmented cells from a known displacement field (demo and tests).

No public tracked-cell data of ventral furrow formation exists, so the demo
compares a simulation with observations *synthesised* from a different,
known deformation (e.g. a run at another resolution or γ) plus noise — never
from the run they are compared with. Every table written here carries
``source = synthetic``, which the readers pick up and every output repeats.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spharm_mech.analysis.flow import flow_at
from spharm_mech.analysis.strain import strain_at
from spharm_mech.surface.mesh import face_areas
from spharm_mech.surface.registration import RigidTransform
from spharm_mech.surface.shape import SHShape
from spharm_mech.surface.triangulate import angles_to_unit_vectors, unit_vectors_to_angles


def sample_material_points(
    shape: SHShape, n: int, rng: np.random.Generator, level: int = 5
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(θ, φ) ``(n,)`` of points spread uniformly by area over ``shape``."""
    mesh = SHShape(shape.coeffs).triangulate(level)
    area = face_areas(mesh.verts, mesh.faces)
    tri = rng.choice(len(area), size=n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    bary = np.column_stack([1 - r1 - r2, r1, r2])
    u = angles_to_unit_vectors(mesh.theta, mesh.phi)[mesh.faces[tri]]
    uq = np.einsum("nc,nck->nk", bary, u)
    return unit_vectors_to_angles(uq / np.linalg.norm(uq, axis=1, keepdims=True))


def synthetic_tracks(
    reference: SHShape,
    truth: SHShape,
    n_tracks: int = 300,
    *,
    times: tuple[float, ...] = (0.0, 5.0, 10.0),
    noise: float = 0.5,
    seed: int = 0,
    raw_transform: RigidTransform | None = None,
) -> pd.DataFrame:
    """Tracks moving with the known deformation ``reference → truth``, plus position noise.

    The material point at (θ, φ) is at ``S̄ + (t / t_last) d`` at time t
    (linear in time), ``d`` the truth displacement, plus iid Gaussian noise of
    standard deviation ``noise`` µm per coordinate and time point.

    Parameters
    ----------
    reference, truth : SHShape
        Undeformed outline and the known deformed shape (canonical, µm).
    n_tracks : int
    times : tuple of float
        Time points (minutes); the last one is the truth shape.
    noise : float
        Position noise (µm).
    seed : int
    raw_transform : RigidTransform, optional
        Applied to all positions (to emulate a microscope frame that needs registration).

    Returns
    -------
    pandas.DataFrame
        Plain tracks ``track_id, t, x, y, z, source`` (``source = "synthetic"``).
    """
    rng = np.random.default_rng(seed)
    theta, phi = sample_material_points(reference, n_tracks, rng)
    flow = flow_at(reference, truth, theta, phi)
    rows = []
    t_last = max(times)
    for t in times:
        pos = flow.position + (t / t_last) * flow.displacement
        pos = pos + noise * rng.standard_normal(pos.shape)
        if raw_transform is not None:
            pos = raw_transform.apply(pos)
        rows.append(
            pd.DataFrame(
                {
                    "track_id": np.arange(n_tracks),
                    "t": t,
                    "x": pos[:, 0],
                    "y": pos[:, 1],
                    "z": pos[:, 2],
                }
            )
        )
    out = pd.concat(rows, ignore_index=True).sort_values(["track_id", "t"], kind="stable")
    out["source"] = "synthetic"
    return out.reset_index(drop=True)


def write_trackmate_csv(tracks: pd.DataFrame, path, *, frame_interval: float = 1.0) -> None:
    """Write tracks as a TrackMate spots export (header + 3 label/unit rows, + ``source``)."""
    frame = np.rint(tracks["t"].to_numpy() / frame_interval).astype(int)
    body = pd.DataFrame(
        {
            "LABEL": [f"ID{i}" for i in range(len(tracks))],
            "ID": np.arange(len(tracks)),
            "TRACK_ID": tracks["track_id"].to_numpy(),
            "QUALITY": 1.0,
            "POSITION_X": tracks["x"].to_numpy(),
            "POSITION_Y": tracks["y"].to_numpy(),
            "POSITION_Z": tracks["z"].to_numpy(),
            "POSITION_T": tracks["t"].to_numpy(),
            "FRAME": frame,
            "source": tracks["source"].to_numpy() if "source" in tracks else "synthetic",
        }
    )
    extra = [
        ["Label", "Spot ID", "Track ID", "Quality", "X", "Y", "Z", "T", "Frame", "Source"],
        ["Label", "Spot ID", "Track ID", "Quality", "X", "Y", "Z", "T", "Frame", "Source"],
        ["", "", "", "(quality)", "(micron)", "(micron)", "(micron)", "(min)", "", ""],
    ]
    with open(path, "w") as fh:
        fh.write(",".join(body.columns) + "\n")
        for row in extra:
            fh.write(",".join(row) + "\n")
        body.to_csv(fh, header=False, index=False)


def synthetic_cells(
    reference: SHShape,
    truth: SHShape,
    n_cells: int = 1000,
    *,
    radius: float = 3.0,
    height: float = 8.0,
    noise: float = 0.05,
    seed: int = 0,
) -> pd.DataFrame:
    """Segmented cells deformed by the known deformation, as ellipsoid semi-axis vectors.

    A cell starts as a flat disc of ``radius`` in the undeformed tangent plane
    (random in-plane orientation) and ``height`` along the normal; its
    in-plane axes are mapped by the truth's deformation gradient F, each
    scaled by ``1 + noise·N(0, 1)``, and its apico-basal axis follows the
    deformed normal. Centroids are at the deformed positions.

    Returns
    -------
    pandas.DataFrame
        ``cell_id, x, y, z, axis1_x … axis3_z, source`` (``source = "synthetic"``).
    """
    rng = np.random.default_rng(seed)
    theta, phi = sample_material_points(reference, n_cells, rng)
    flow = flow_at(reference, truth, theta, phi)
    strain = strain_at(reference, truth, theta, phi)
    n_ref = strain.normal_reference
    tmp = np.where(np.abs(n_ref[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    e1 = np.cross(n_ref, tmp)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n_ref, e1)
    ang = rng.uniform(0, np.pi, n_cells)[:, None]
    d1 = np.cos(ang) * e1 + np.sin(ang) * e2
    d2 = -np.sin(ang) * e1 + np.cos(ang) * e2
    a1 = np.einsum("nij,nj->ni", strain.F, radius * d1) * (
        1 + noise * rng.standard_normal((n_cells, 1))
    )
    a2 = np.einsum("nij,nj->ni", strain.F, radius * d2) * (
        1 + noise * rng.standard_normal((n_cells, 1))
    )
    a3 = height * strain.normal_deformed
    pos = flow.position + flow.displacement
    out = pd.DataFrame(
        {"cell_id": np.arange(n_cells), "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}
    )
    for i, a in enumerate((a1, a2, a3), start=1):
        for j, c in enumerate("xyz"):
            out[f"axis{i}_{c}"] = a[:, j]
    out["source"] = "synthetic"
    return out
