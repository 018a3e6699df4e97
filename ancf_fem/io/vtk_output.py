"""VTK/ParaView output of ANCF beams: tube and centre-line meshes, .vtu/.pvd writers and PNG snapshots."""

from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import meshio
import numpy as np

from .atomic import atomic_path, atomic_write

__all__ = [
    "BeamSamples",
    "tube_mesh",
    "centreline_mesh",
    "write_vtu",
    "write_frames",
    "PvdWriter",
    "merge_meshes",
    "snapshot_png",
]

# Names the output functions add themselves; user fields may not shadow them.
_RESERVED_FIELDS = ("s", "displacement", "beam_id")


@dataclass
class BeamSamples:
    """ANCF field of one beam sampled at n stations along its centre line."""

    name: str
    s: np.ndarray  # (n,) reference arc length
    r: np.ndarray  # (n, 3) centre-line positions
    r_y: np.ndarray  # (n, 3) section gradient dr/dy (neither unit nor orthogonal in general)
    r_z: np.ndarray  # (n, 3) section gradient dr/dz
    outline: np.ndarray  # (m, 2) section boundary (y, z), counter-clockwise
    point_data: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (n,), (n, k) or (n, a, b)
    displacement: np.ndarray | None = None  # (n, 3) centre-line displacement
    surface_data: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (n, m): per outline point (tubes)

    def __post_init__(self) -> None:
        self.s = np.asarray(self.s, dtype=float)
        if self.s.ndim != 1 or self.s.size < 2:
            raise ValueError(f"{self.name}: s must have shape (n,) with n >= 2, got {self.s.shape}")
        n = self.s.size
        for attr in ("r", "r_y", "r_z"):
            arr = np.asarray(getattr(self, attr), dtype=float)
            if arr.shape != (n, 3):
                raise ValueError(f"{self.name}: {attr} must have shape ({n}, 3), got {arr.shape}")
            setattr(self, attr, arr)
        if self.displacement is not None:
            self.displacement = np.asarray(self.displacement, dtype=float)
            if self.displacement.shape != (n, 3):
                raise ValueError(
                    f"{self.name}: displacement must have shape ({n}, 3), got {self.displacement.shape}"
                )

        self.outline = np.asarray(self.outline, dtype=float)
        if self.outline.ndim != 2 or self.outline.shape[1] != 2 or self.outline.shape[0] < 3:
            raise ValueError(f"{self.name}: outline must have shape (m, 2) with m >= 3, got {self.outline.shape}")
        # Cap and side-face orientation (outward normals) rely on the outline being counter-clockwise.
        if _shoelace(self.outline) <= 0.0:
            raise ValueError(f"{self.name}: outline must be counter-clockwise with positive area")

        checked: dict[str, np.ndarray] = {}
        for key, value in self.point_data.items():
            if key in _RESERVED_FIELDS:
                raise ValueError(f"{self.name}: point_data name {key!r} is reserved")
            arr = np.asarray(value)
            if arr.ndim not in (1, 2, 3) or arr.shape[0] != n:
                raise ValueError(
                    f"{self.name}: point_data[{key!r}] must have shape (n,), (n, k) or (n, a, b) "
                    f"with n = {n}, got {arr.shape}"
                )
            checked[key] = arr
        self.point_data = checked

        surface: dict[str, np.ndarray] = {}
        for key, value in self.surface_data.items():
            if key in _RESERVED_FIELDS or key in checked:
                raise ValueError(f"{self.name}: surface_data name {key!r} is reserved or already point data")
            arr = np.asarray(value, dtype=float)
            if arr.shape != (n, self.outline.shape[0]):
                raise ValueError(f"{self.name}: surface_data[{key!r}] must have shape (n, m) = "
                                 f"({n}, {self.outline.shape[0]}), got {arr.shape}")
            surface[key] = arr
        self.surface_data = surface

        arrays = [self.s, self.r, self.r_y, self.r_z, self.outline]
        if self.displacement is not None:
            arrays.append(self.displacement)
        if not all(np.isfinite(a).all() for a in arrays):
            raise ValueError(f"{self.name}: sample data contain non-finite values")

    @property
    def n_stations(self) -> int:
        return self.s.size

    @property
    def n_outline(self) -> int:
        return self.outline.shape[0]


def _shoelace(yz: np.ndarray) -> float:
    """Signed area of a closed 2D polygon given by its vertices (positive if counter-clockwise)."""
    y, z = yz[:, 0], yz[:, 1]
    return 0.5 * float(np.sum(y * np.roll(z, -1) - np.roll(y, -1) * z))


def _flatten_field(arr: np.ndarray) -> np.ndarray:
    """Reshape a per-point field to (N,) or (N, k): VTU stores tensors as flat components."""
    arr = np.asarray(arr)
    if arr.ndim > 2:
        # Row-major flattening of a 3x3 tensor gives ParaView's XX, XY, XZ, YX, ... component order.
        arr = arr.reshape(arr.shape[0], -1)
    return np.ascontiguousarray(arr)


def _station_fields(samples: BeamSamples) -> dict[str, np.ndarray]:
    """All per-station fields (s, displacement, user point data), flattened for VTU."""
    fields: dict[str, np.ndarray] = {"s": samples.s}
    if samples.displacement is not None:
        fields["displacement"] = samples.displacement
    for key, value in samples.point_data.items():
        fields[key] = _flatten_field(value)
    return fields


def tube_mesh(samples: BeamSamples) -> meshio.Mesh:
    """Closed deformed tube surface X = r + y r_y + z r_z over all stations and outline points.

    Points are ordered station-major (index i*m + j) followed by the two cap centres r[0] and r[-1].
    Cells: one "quad" block for the sides, one "triangle" block for both end-cap fans.
    """
    n, m = samples.n_stations, samples.n_outline
    y, z = samples.outline[:, 0], samples.outline[:, 1]
    surface = (
        samples.r[:, None, :]
        + y[None, :, None] * samples.r_y[:, None, :]
        + z[None, :, None] * samples.r_z[:, None, :]
    ).reshape(n * m, 3)
    points = np.concatenate([surface, samples.r[[0, -1]]], axis=0)

    i = np.arange(n - 1)[:, None]
    j = np.arange(m)[None, :]
    j_next = (j + 1) % m  # wrap around the outline to close the tube
    # (j -> j+1) runs counter-clockwise in the section and (i -> i+1) along the axis, so this
    # vertex order gives outward normals whenever det[r_x, r_y, r_z] > 0.
    quads = np.stack(
        np.broadcast_arrays(i * m + j, i * m + j_next, (i + 1) * m + j_next, (i + 1) * m + j), axis=-1
    ).reshape(-1, 4)

    first_centre, last_centre = n * m, n * m + 1
    jj, jj_next = j.ravel(), j_next.ravel()
    # Start cap faces backwards (reversed order), end cap forwards, so both normals point out.
    start_cap = np.stack([np.full(m, first_centre), jj_next, jj], axis=-1)
    end_cap = np.stack([np.full(m, last_centre), (n - 1) * m + jj, (n - 1) * m + jj_next], axis=-1)
    triangles = np.concatenate([start_cap, end_cap], axis=0)

    # Station values are repeated for the m outline points of a station, then the cap centres
    # take the values of the end stations.
    point_data = {
        key: np.ascontiguousarray(np.concatenate([np.repeat(value, m, axis=0), value[[0, -1]]], axis=0))
        for key, value in _station_fields(samples).items()
    }
    # fields on the surface: one value per outline point; a cap centre takes the mean of its station's outline
    for key, value in samples.surface_data.items():
        point_data[key] = np.ascontiguousarray(np.concatenate([value.reshape(-1), value[[0, -1]].mean(axis=1)]))
    return meshio.Mesh(
        points,
        [("quad", quads.astype(np.int64)), ("triangle", triangles.astype(np.int64))],
        point_data=point_data,
    )


def centreline_mesh(samples: BeamSamples) -> meshio.Mesh:
    """Centre line as a polyline of "line" cells between consecutive stations, with all station fields."""
    n = samples.n_stations
    lines = np.stack([np.arange(n - 1), np.arange(1, n)], axis=-1).astype(np.int64)
    return meshio.Mesh(samples.r.copy(), [("line", lines)], point_data=_station_fields(samples))


def _atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    atomic_write(path, lambda fh: fh.write(data))


def write_vtu(path: str | os.PathLike[str], mesh: meshio.Mesh) -> Path:
    """Write `mesh` to a .vtu file atomically (whole or not at all), creating parent directories."""
    target = Path(path)
    with atomic_path(target) as tmp:
        # file_format is explicit because the temporary name does not end in .vtu.
        meshio.write(tmp, mesh, file_format="vtu")
    return target


def _pvd_bytes(entries: Sequence[tuple[float, int, str]]) -> bytes:
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time, part, file in entries:
        # repr() round-trips the float exactly.
        ET.SubElement(collection, "DataSet", timestep=repr(float(time)), group="", part=str(part), file=file)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


class PvdWriter:
    """Time series writer: one .vtu per frame plus a .pvd collection rewritten after every frame.

    Because the .pvd is rewritten (atomically) after each frame, an interrupted run leaves a
    valid collection listing every completed frame.
    """

    def __init__(self, directory: str | os.PathLike[str], stem: str) -> None:
        if not stem or Path(stem).name != stem:
            raise ValueError(f"stem must be a plain file name without directories, got {stem!r}")
        self.directory = Path(directory)
        self.stem = stem
        self._entries: list[tuple[float, int, str]] = []
        self._closed = False
        self.directory.mkdir(parents=True, exist_ok=True)

    @property
    def pvd_path(self) -> Path:
        return self.directory / f"{self.stem}.pvd"

    @property
    def n_frames(self) -> int:
        return len(self._entries)

    def add(self, mesh: meshio.Mesh, time: float, part: int = 0) -> Path:
        """Write one frame (`stem_NNNNNN.vtu`) and rewrite the collection; return the .vtu path."""
        if self._closed:
            raise RuntimeError("PvdWriter is closed")
        time = float(time)
        if not np.isfinite(time):
            raise ValueError(f"time must be finite, got {time}")
        name = f"{self.stem}_{len(self._entries):06d}.vtu"
        vtu_path = write_vtu(self.directory / name, mesh)
        # File names are relative to the .pvd, so the output directory can be moved as a whole.
        self._entries.append((time, int(part), name))
        _atomic_write_bytes(self.pvd_path, _pvd_bytes(self._entries))
        return vtu_path

    def close(self) -> Path:
        """Make sure the .pvd exists (also for zero frames) and refuse further frames."""
        if not self._closed:
            _atomic_write_bytes(self.pvd_path, _pvd_bytes(self._entries))
            self._closed = True
        return self.pvd_path

    def __enter__(self) -> PvdWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # Exceptions propagate; the collection already lists all frames written before them.
        self.close()


def write_frames(
    directory: str | os.PathLike[str],
    stem: str,
    frames: Sequence[meshio.Mesh],
    times: Sequence[float],
) -> Path:
    """Write frames as `stem_NNNNNN.vtu` plus the collection `stem.pvd`; return the .pvd path."""
    if len(frames) != len(times):
        raise ValueError(f"got {len(frames)} frames but {len(times)} times")
    with PvdWriter(directory, stem) as writer:
        for mesh, time in zip(frames, times):
            writer.add(mesh, time)
    return writer.pvd_path


def merge_meshes(meshes: Sequence[meshio.Mesh]) -> meshio.Mesh:
    """Merge several meshes (e.g. beams) into one, adding a `beam_id` point field.

    Point fields missing on some meshes are filled with zeros of the same per-point shape.
    Cell blocks of the same type are joined; cell data and field data are not carried over.
    """
    if len(meshes) == 0:
        raise ValueError("merge_meshes needs at least one mesh")

    # Per-point shape and dtype of every field, in first-seen order.
    specs: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
    for mesh in meshes:
        for key, value in mesh.point_data.items():
            if key == "beam_id":
                continue  # recomputed below
            arr = np.asarray(value)
            trailing = arr.shape[1:]
            if key in specs:
                if specs[key][0] != trailing:
                    raise ValueError(
                        f"point field {key!r} has per-point shape {trailing} on one mesh and {specs[key][0]} on another"
                    )
                specs[key] = (trailing, np.result_type(specs[key][1], arr.dtype))
            else:
                specs[key] = (trailing, arr.dtype)

    point_chunks: list[np.ndarray] = []
    cell_chunks: dict[str, list[np.ndarray]] = {}
    field_chunks: dict[str, list[np.ndarray]] = {key: [] for key in specs}
    beam_id: list[np.ndarray] = []
    offset = 0
    for index, mesh in enumerate(meshes):
        pts = np.asarray(mesh.points, dtype=float)
        n_pts = pts.shape[0]
        point_chunks.append(pts)
        for block in mesh.cells:
            cell_chunks.setdefault(block.type, []).append(np.asarray(block.data, dtype=np.int64) + offset)
        for key, (trailing, dtype) in specs.items():
            if key in mesh.point_data:
                field_chunks[key].append(np.asarray(mesh.point_data[key]).astype(dtype, copy=False))
            else:
                field_chunks[key].append(np.zeros((n_pts, *trailing), dtype=dtype))
        beam_id.append(np.full(n_pts, index, dtype=np.int64))
        offset += n_pts

    point_data = {key: np.concatenate(chunks, axis=0) for key, chunks in field_chunks.items()}
    point_data["beam_id"] = np.concatenate(beam_id)
    cells = [(cell_type, np.concatenate(chunks, axis=0)) for cell_type, chunks in cell_chunks.items()]
    return meshio.Mesh(np.concatenate(point_chunks, axis=0), cells, point_data=point_data)


def _is_line_mesh(mesh: meshio.Mesh) -> bool:
    return all(block.type in ("line", "line3") for block in mesh.cells)


_WINDOW_VARIABLE = "VTK_DEFAULT_OPENGL_WINDOW"


@contextmanager
def _headless_window() -> Iterator:
    """While a render window is created: on Linux without an X or Wayland display, VTK's render-window
    factory tries X first, prints "bad X server connection" and only then falls back to EGL; naming EGL up
    front (VTK's own ``VTK_DEFAULT_OPENGL_WINDOW`` switch) skips the failed attempt and its warning. The
    factory reads the variable when the window is made, so it is set for that moment only (a value the
    user set is left alone)."""
    hint = (sys.platform.startswith("linux") and not os.environ.get("DISPLAY")
            and not os.environ.get("WAYLAND_DISPLAY") and _WINDOW_VARIABLE not in os.environ)
    if hint:
        os.environ[_WINDOW_VARIABLE] = "vtkEGLRenderWindow"
    try:
        yield
    finally:
        if hint:
            os.environ.pop(_WINDOW_VARIABLE, None)


@contextmanager
def offscreen_plotter(pv, what: str, target, window_size, **kwargs) -> Iterator:
    """A white off-screen pyvista plotter (``kwargs``: shape, border), closed afterwards whatever happens; any
    failure while it renders becomes a RuntimeError naming ``what`` and ``target``."""
    plotter = None
    try:
        with _headless_window():
            plotter = pv.Plotter(off_screen=True, window_size=[int(window_size[0]), int(window_size[1])], **kwargs)
        plotter.set_background("white")
        yield plotter
    except Exception as exc:
        raise RuntimeError(f"pyvista could not render the {what} {target} off-screen: {exc}") from exc
    finally:
        if plotter is not None:
            plotter.close()


def snapshot_png(
    meshes: meshio.Mesh | Sequence[meshio.Mesh],
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    window_size: tuple[int, int] = (1200, 800),
    scalars: str | None = None,
) -> Path:
    """Render meshes off-screen with pyvista to a PNG (written atomically); colour by `scalars` if given.

    Vector/tensor fields are coloured by their magnitude, with one colour range shared by all meshes.
    Raises RuntimeError if pyvista/VTK cannot render.
    """
    mesh_list = [meshes] if isinstance(meshes, meshio.Mesh) else list(meshes)
    if not mesh_list:
        raise ValueError("snapshot_png needs at least one mesh")
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - pyvista is a dependency
        raise RuntimeError("snapshot_png needs pyvista, which could not be imported") from exc

    # Scalar values per mesh (None where the field is absent), reduced to magnitudes.
    values: list[np.ndarray | None] = []
    label = scalars
    if scalars is not None:
        for mesh in mesh_list:
            if scalars in mesh.point_data:
                arr = np.asarray(mesh.point_data[scalars], dtype=float)
                arr = arr.reshape(arr.shape[0], -1)
                if arr.shape[1] > 1:
                    label = f"|{scalars}|"
                    arr = np.linalg.norm(arr, axis=1, keepdims=True)
                values.append(arr[:, 0])
            else:
                values.append(None)
        present = [v for v in values if v is not None]
        if not present:
            raise ValueError(f"no mesh has a point field named {scalars!r}")
        lo = min(float(v.min()) for v in present)
        hi = max(float(v.max()) for v in present)
        if hi <= lo:  # a constant field needs a non-empty colour range
            pad = max(abs(lo), 1.0) * 1e-6
            lo, hi = lo - pad, hi + pad
    else:
        values = [None] * len(mesh_list)

    target = Path(path)
    with offscreen_plotter(pv, "snapshot", target, window_size) as plotter:
        for mesh, vals in zip(mesh_list, values):
            grid = pv.from_meshio(mesh)
            style: dict[str, object] = {}
            if _is_line_mesh(mesh):
                style.update(line_width=3.0)
            else:
                style.update(smooth_shading=False, show_edges=False)
            if vals is not None:
                grid.point_data[label] = vals
                plotter.add_mesh(
                    grid, scalars=label, clim=(lo, hi), scalar_bar_args={"title": label, "color": "black"}, **style
                )
            else:
                plotter.add_mesh(grid, color="black" if _is_line_mesh(mesh) else "lightsteelblue", **style)
        if title:
            plotter.add_text(title, position="upper_edge", font_size=12, color="black")
        plotter.view_isometric()
        plotter.reset_camera()  # fit the whole model into the view
        # pyvista picks the image format from the suffix, so the temporary name ends in .png.
        with atomic_path(target, suffix=".tmp.png") as tmp:
            plotter.screenshot(str(tmp))
            if not tmp.is_file() or tmp.stat().st_size == 0:
                raise RuntimeError("pyvista produced no image")
    return target
