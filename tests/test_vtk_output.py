"""Tests for the VTK/ParaView output of ANCF beams (ancf_fem.io.vtk_output)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

from ancf_fem.io import vtk_output
from ancf_fem.io.vtk_output import (
    BeamSamples,
    PvdWriter,
    centreline_mesh,
    merge_meshes,
    snapshot_png,
    tube_mesh,
    write_frames,
    write_vtu,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def rectangle(b: float, h: float) -> np.ndarray:
    """Counter-clockwise corners of a b x h rectangle centred on the axis."""
    return np.array([[-b / 2, -h / 2], [b / 2, -h / 2], [b / 2, h / 2], [-b / 2, h / 2]])


def circle(d: float, m: int) -> np.ndarray:
    phi = 2 * np.pi * np.arange(m) / m
    return 0.5 * d * np.column_stack([np.cos(phi), np.sin(phi)])


def straight_beam(n: int = 5, length: float = 2.0, outline: np.ndarray | None = None, **extra) -> BeamSamples:
    """Undeformed straight beam along e1 with r_y = e2, r_z = e3."""
    s = np.linspace(0.0, length, n)
    r = np.column_stack([s, np.zeros(n), np.zeros(n)])
    return BeamSamples(
        name="beam",
        s=s,
        r=r,
        r_y=np.tile([0.0, 1.0, 0.0], (n, 1)),
        r_z=np.tile([0.0, 0.0, 1.0], (n, 1)),
        outline=rectangle(0.2, 0.1) if outline is None else outline,
        **extra,
    )


def deformed_beam(n: int = 7, m: int = 4) -> BeamSamples:
    """A bent, twisted, sheared beam with every kind of point field."""
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, 1.0, n)
    r = np.column_stack([np.sin(s), 1.0 - np.cos(s), 0.1 * s**2])
    twist = 0.5 * s
    r_y = np.column_stack([0.1 * s, np.cos(twist), np.sin(twist)]) * 1.05
    r_z = np.column_stack([np.zeros(n), -np.sin(twist), np.cos(twist)]) * 0.97 + 0.05 * r_y
    outline = rectangle(0.2, 0.1) if m == 4 else circle(0.1, m)
    return BeamSamples(
        name="deformed",
        s=s,
        r=r,
        r_y=r_y,
        r_z=r_z,
        outline=outline,
        point_data={
            "axial_strain": rng.normal(size=n),
            "curvature": rng.normal(size=(n, 3)),
            "triad": rng.normal(size=(n, 3, 3)),
        },
        displacement=rng.normal(size=(n, 3)),
    )


def section_points(mesh: meshio.Mesh, n: int, m: int) -> np.ndarray:
    """Surface points of a tube mesh as (n stations, m outline points, 3)."""
    return mesh.points[: n * m].reshape(n, m, 3)


def polygon_area_3d(poly: np.ndarray) -> np.ndarray:
    """Area of planar polygons (..., m, 3) via the vector shoelace formula."""
    cross = np.cross(poly, np.roll(poly, -1, axis=-2))
    return 0.5 * np.linalg.norm(cross.sum(axis=-2), axis=-1)


def cells_of(mesh: meshio.Mesh, cell_type: str) -> np.ndarray:
    blocks = [block.data for block in mesh.cells if block.type == cell_type]
    return np.concatenate(blocks) if blocks else np.empty((0, 0), dtype=int)


def temp_leftovers(directory: Path) -> list[Path]:
    return [p for p in directory.rglob("*") if ".tmp" in p.name]


def test_tube_read_back_has_n_times_m_points_plus_two_cap_centres_and_all_fields(tmp_path: Path) -> None:
    n, m = 7, 4
    samples = deformed_beam(n, m)
    path = write_vtu(tmp_path / "tube.vtu", tube_mesh(samples))
    mesh = meshio.read(path)

    assert mesh.points.shape == (n * m + 2, 3)
    assert cells_of(mesh, "quad").shape == ((n - 1) * m, 4)
    assert cells_of(mesh, "triangle").shape == (2 * m, 3)
    assert mesh.point_data["s"].shape == (n * m + 2,)
    assert mesh.point_data["displacement"].shape == (n * m + 2, 3)
    assert mesh.point_data["axial_strain"].shape == (n * m + 2,)
    assert mesh.point_data["curvature"].shape == (n * m + 2, 3)
    assert mesh.point_data["triad"].shape == (n * m + 2, 9)
    # Station values are broadcast to every outline point of the station and to the cap centres.
    triad = mesh.point_data["triad"]
    np.testing.assert_array_equal(triad[: n * m].reshape(n, m, 9), np.repeat(samples.point_data["triad"].reshape(n, 1, 9), m, axis=1))
    np.testing.assert_array_equal(triad[n * m], samples.point_data["triad"][0].ravel())
    np.testing.assert_array_equal(triad[n * m + 1], samples.point_data["triad"][-1].ravel())
    # Cap centres are the centre-line end points.
    np.testing.assert_allclose(mesh.points[n * m], samples.r[0])
    np.testing.assert_allclose(mesh.points[n * m + 1], samples.r[-1])


def test_tube_points_are_r_plus_y_r_y_plus_z_r_z() -> None:
    n, m = 7, 4
    samples = deformed_beam(n, m)
    pts = section_points(tube_mesh(samples), n, m)
    y, z = samples.outline.T
    for i in range(n):
        expected = samples.r[i] + np.outer(y, samples.r_y[i]) + np.outer(z, samples.r_z[i])
        np.testing.assert_allclose(pts[i], expected, rtol=0, atol=1e-15)


def test_tube_surface_is_closed_every_edge_shared_by_two_faces() -> None:
    mesh = tube_mesh(deformed_beam(6, 12))
    edges = []
    for block in mesh.cells:
        faces = block.data
        edges.append(np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2))
    edges = np.sort(np.concatenate(edges), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)


def test_tube_faces_point_outwards_for_a_straight_circular_beam() -> None:
    n, m = 4, 16
    mesh = tube_mesh(straight_beam(n, outline=circle(0.3, m)))
    pts = mesh.points
    centroid_axis = np.array([1.0, 0.0, 0.0])
    quads = cells_of(mesh, "quad")
    normal = np.cross(pts[quads[:, 1]] - pts[quads[:, 0]], pts[quads[:, 3]] - pts[quads[:, 0]])
    centre = pts[quads].mean(axis=1)
    radial = centre - np.outer(centre @ centroid_axis, centroid_axis)
    assert np.all(np.einsum("ij,ij->i", normal, radial) > 0)
    tris = cells_of(mesh, "triangle")
    tri_normal = np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]])
    assert np.all(tri_normal[:m, 0] < 0)  # start cap faces -e1
    assert np.all(tri_normal[m:, 0] > 0)  # end cap faces +e1


def test_rigidly_rotated_and_translated_samples_give_rotated_and_translated_tube() -> None:
    rng = np.random.default_rng(7)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    t = np.array([1.5, -2.0, 0.25])
    base = deformed_beam(9, 24)
    moved = BeamSamples(
        name=base.name,
        s=base.s,
        r=base.r @ q.T + t,
        r_y=base.r_y @ q.T,
        r_z=base.r_z @ q.T,
        outline=base.outline,
        point_data=base.point_data,
        displacement=base.displacement,
    )
    tube0, tube1 = tube_mesh(base), tube_mesh(moved)
    np.testing.assert_allclose(tube1.points, tube0.points @ q.T + t, rtol=0, atol=1e-13)
    for a, b in zip(tube0.cells, tube1.cells):
        assert a.type == b.type
        np.testing.assert_array_equal(a.data, b.data)
    line0, line1 = centreline_mesh(base), centreline_mesh(moved)
    np.testing.assert_allclose(line1.points, line0.points @ q.T + t, rtol=0, atol=1e-13)


def test_undeformed_rectangular_section_area_equals_b_times_h_at_every_station() -> None:
    b, h, n = 0.3, 0.07, 11
    samples = straight_beam(n, outline=rectangle(b, h))
    pts = section_points(tube_mesh(samples), n, 4)
    # Each section lies in the plane x = s_i; shoelace formula in its (y, z) coordinates.
    np.testing.assert_allclose(pts[..., 0], np.repeat(samples.s[:, None], 4, axis=1), atol=1e-15)
    y, z = pts[..., 1], pts[..., 2]
    area = 0.5 * np.sum(y * np.roll(z, -1, axis=1) - np.roll(y, -1, axis=1) * z, axis=1)
    np.testing.assert_allclose(area, b * h, rtol=0, atol=1e-12)


def test_sheared_section_area_scales_with_norm_of_r_y_cross_r_z() -> None:
    b, h = 0.3, 0.07
    samples = deformed_beam(9, 4)
    samples = BeamSamples(samples.name, samples.s, samples.r, samples.r_y, samples.r_z, rectangle(b, h))
    pts = section_points(tube_mesh(samples), 9, 4)
    expected = b * h * np.linalg.norm(np.cross(samples.r_y, samples.r_z), axis=1)
    np.testing.assert_allclose(polygon_area_3d(pts), expected, rtol=1e-12)


def test_circular_section_with_64_points_has_regular_polygon_area_close_to_pi_d2_over_4() -> None:
    d, m, n = 0.12, 64, 3
    pts = section_points(tube_mesh(straight_beam(n, outline=circle(d, m))), n, m)
    area = polygon_area_3d(pts)
    polygon_exact = 0.5 * m * (d / 2) ** 2 * np.sin(2 * np.pi / m)
    disc = np.pi * d**2 / 4
    np.testing.assert_allclose(area, polygon_exact, rtol=0, atol=1e-12)
    # The inscribed polygon is smaller than the disc by exactly its discretization error.
    assert np.all(area < disc)
    assert np.all(disc - area <= (disc - polygon_exact) * (1 + 1e-9))
    assert np.all((disc - area) / disc < (2 * np.pi / m) ** 2 / 6)  # leading-order error bound


def test_centreline_read_back_has_n_points_n_minus_1_lines_and_flattened_tensors(tmp_path: Path) -> None:
    n = 7
    samples = deformed_beam(n)
    mesh = meshio.read(write_vtu(tmp_path / "line.vtu", centreline_mesh(samples)))
    assert mesh.points.shape == (n, 3)
    lines = cells_of(mesh, "line")
    np.testing.assert_array_equal(lines, np.column_stack([np.arange(n - 1), np.arange(1, n)]))
    np.testing.assert_allclose(mesh.point_data["s"], samples.s)
    np.testing.assert_allclose(mesh.point_data["displacement"], samples.displacement)
    np.testing.assert_allclose(mesh.point_data["curvature"], samples.point_data["curvature"])
    np.testing.assert_allclose(mesh.point_data["triad"], samples.point_data["triad"].reshape(n, 9))
    np.testing.assert_allclose(mesh.point_data["triad"].reshape(n, 3, 3), samples.point_data["triad"])


def test_write_vtu_creates_parent_directories_and_leaves_no_temp_files(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "tube.vtu"
    write_vtu(path, tube_mesh(straight_beam()))
    assert path.is_file()
    assert sorted(p.name for p in path.parent.iterdir()) == ["tube.vtu"]
    assert temp_leftovers(tmp_path) == []


def test_failed_write_vtu_keeps_old_file_and_leaves_no_temp_files(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "tube.vtu"
    write_vtu(path, tube_mesh(straight_beam()))
    before = path.read_bytes()

    def broken_write(filename, mesh, file_format=None, **kwargs):
        Path(filename).write_bytes(b"<partial")
        raise OSError("disk full")

    monkeypatch.setattr(vtk_output.meshio, "write", broken_write)
    with pytest.raises(OSError, match="disk full"):
        write_vtu(path, tube_mesh(deformed_beam()))
    assert path.read_bytes() == before
    assert temp_leftovers(tmp_path) == []


def test_pvd_is_valid_xml_listing_all_frames_with_relative_paths(tmp_path: Path) -> None:
    frames = [tube_mesh(deformed_beam()) for _ in range(3)]
    times = [0.0, 0.1, 0.25]
    pvd = write_frames(tmp_path / "out", "beam", frames, times)
    assert pvd == tmp_path / "out" / "beam.pvd"
    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    datasets = root.findall("./Collection/DataSet")
    assert [float(ds.get("timestep")) for ds in datasets] == times
    assert [ds.get("file") for ds in datasets] == [f"beam_{k:06d}.vtu" for k in range(3)]
    for ds in datasets:
        assert ds.get("part") == "0"
        assert not Path(ds.get("file")).is_absolute()
        mesh = meshio.read(pvd.parent / ds.get("file"))
        assert mesh.points.shape == frames[0].points.shape
    assert temp_leftovers(tmp_path) == []


def test_write_frames_rejects_mismatched_times(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        write_frames(tmp_path, "beam", [tube_mesh(straight_beam())], [0.0, 1.0])


def test_pvd_writer_keeps_completed_frames_when_the_run_raises(tmp_path: Path) -> None:
    mesh = centreline_mesh(deformed_beam())
    with pytest.raises(RuntimeError, match="solver diverged"):
        with PvdWriter(tmp_path, "run") as writer:
            writer.add(mesh, 0.0)
            writer.add(mesh, 0.5)
            raise RuntimeError("solver diverged")
    datasets = ET.parse(tmp_path / "run.pvd").getroot().findall("./Collection/DataSet")
    assert [ds.get("file") for ds in datasets] == ["run_000000.vtu", "run_000001.vtu"]
    assert [float(ds.get("timestep")) for ds in datasets] == [0.0, 0.5]
    assert all((tmp_path / ds.get("file")).is_file() for ds in datasets)


def test_pvd_writer_keeps_completed_frames_when_writing_a_frame_fails(tmp_path: Path, monkeypatch) -> None:
    mesh = centreline_mesh(deformed_beam())
    writer = PvdWriter(tmp_path, "run")
    writer.add(mesh, 0.0)

    def broken_write(filename, mesh, file_format=None, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(vtk_output.meshio, "write", broken_write)
    with pytest.raises(OSError):
        writer.add(mesh, 1.0)
    datasets = ET.parse(writer.pvd_path).getroot().findall("./Collection/DataSet")
    assert [ds.get("file") for ds in datasets] == ["run_000000.vtu"]
    assert not (tmp_path / "run_000001.vtu").exists()
    assert temp_leftovers(tmp_path) == []


def test_pvd_writer_with_no_frames_writes_an_empty_collection(tmp_path: Path) -> None:
    with PvdWriter(tmp_path, "empty"):
        pass
    root = ET.parse(tmp_path / "empty.pvd").getroot()
    assert root.find("Collection") is not None
    assert root.findall("./Collection/DataSet") == []


def test_merge_offsets_cells_fills_missing_fields_with_zeros_and_adds_beam_id() -> None:
    a = tube_mesh(deformed_beam(5, 4))
    b = tube_mesh(straight_beam(3, outline=circle(0.1, 8)))  # has no displacement or triad
    merged = merge_meshes([a, b])
    na, nb = len(a.points), len(b.points)
    assert merged.points.shape == (na + nb, 3)
    np.testing.assert_array_equal(merged.point_data["beam_id"], np.r_[np.zeros(na), np.ones(nb)])
    quads = cells_of(merged, "quad")
    np.testing.assert_array_equal(quads, np.concatenate([cells_of(a, "quad"), cells_of(b, "quad") + na]))
    assert merged.point_data["triad"].shape == (na + nb, 9)
    np.testing.assert_array_equal(merged.point_data["triad"][na:], 0.0)
    np.testing.assert_array_equal(merged.point_data["displacement"][:na], a.point_data["displacement"])
    np.testing.assert_array_equal(merged.point_data["displacement"][na:], 0.0)
    np.testing.assert_array_equal(merged.point_data["s"], np.r_[a.point_data["s"], b.point_data["s"]])


def test_merged_tube_and_centreline_round_trip_through_vtu(tmp_path: Path) -> None:
    samples = deformed_beam()
    merged = merge_meshes([tube_mesh(samples), centreline_mesh(samples)])
    mesh = meshio.read(write_vtu(tmp_path / "merged.vtu", merged))
    assert {block.type for block in mesh.cells} == {"quad", "triangle", "line"}
    assert set(mesh.point_data) >= {"s", "displacement", "axial_strain", "curvature", "triad", "beam_id"}


def test_clockwise_outline_is_rejected() -> None:
    with pytest.raises(ValueError, match="counter-clockwise"):
        straight_beam(outline=rectangle(0.2, 0.1)[::-1])


def test_mismatched_point_data_length_is_rejected() -> None:
    with pytest.raises(ValueError, match="point_data"):
        straight_beam(5, point_data={"bad": np.zeros(4)})


def test_snapshot_png_writes_a_png_larger_than_1kb(tmp_path: Path) -> None:
    samples = deformed_beam(4, 8)
    path = tmp_path / "pics" / "snap.png"
    out = snapshot_png(
        [tube_mesh(samples), centreline_mesh(samples)],
        path,
        title="tiny tube",
        window_size=(160, 120),
        scalars="displacement",
    )
    assert out == path
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 1024
    assert temp_leftovers(tmp_path) == []


def test_snapshot_png_with_unknown_scalars_raises(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no mesh has"):
        snapshot_png(tube_mesh(straight_beam()), tmp_path / "x.png", scalars="nope")
