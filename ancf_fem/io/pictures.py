"""Pictures of results, all off-screen: the deformed tubes over a ghost of the reference shape, coloured by a
field with its scale and units, an axes triad, supports and loads as glyphs and a title with the key numbers
(pyvista); a grid of mode shapes; the load-displacement curve of a static path and the energies and end-point
trajectories of a motion (matplotlib); an animated GIF of a motion (pyvista frames, written by Pillow).

Every function writes its file whole or not at all (``atomic.py``) and returns its path."""
from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..post.resultants import UNITS, default_stations, of_state
from ..post.units import UNIT_NAMES, unit, unit_names
from .atomic import atomic_path
from .output import StateSamples, sample, state_samples
from .vtk_output import merge_meshes, offscreen_plotter, tube_mesh

__all__ = ["FIELD_DIMENSIONS", "UNIT_NAMES", "DEFAULT_FIELDS", "default_field", "state_picture", "modes_picture",
           "load_path_plot", "section_forces_plot", "motion_plot", "animation_gif", "supports", "point_loads"]

#: what each point-data array measures (vector and tensor fields are shown by their magnitude)
FIELD_DIMENSIONS = {"displacement": "length", "s": "length", "curvature": "1/length", "twist_rate": "rad/length",
                    "axial_stretch": "1", "shear_measure": "1", "load_factor": "1", "von_mises": "stress",
                    "von_mises_max": "stress", "axial_stress": "stress", "shear_stress": "stress",
                    "axial_force": "force", "shear_force": "force", "shear_force_n": "force",
                    "shear_force_b": "force", "section_force": "force", "torque": "force*length",
                    "bending_moment": "force*length", "bending_moment_n": "force*length",
                    "bending_moment_b": "force*length", "section_moment": "force*length"}
#: the colour field of a picture when none is named: the first one the tubes carry (stresses and moments
#: come from the section resultants where the elastic model has them, else the displacement is shown)
DEFAULT_FIELDS = ("von_mises", "bending_moment", "displacement")
#: display names where the array name is not one
_TITLES = {"von_mises": "von Mises stress", "von_mises_max": "largest von Mises stress", "s": "arc length"}
_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"))
_GHOST, _TUBE_CMAP = "#9a9a9a", "viridis"
_FORCE, _MOMENT, _SUPPORT = "#d62728", "#9467bd", "#404040"


def default_field(point_data: Mapping[str, np.ndarray]) -> str:
    """The first of DEFAULT_FIELDS that ``point_data`` holds."""
    return next((f for f in DEFAULT_FIELDS if f in point_data), "displacement")


def _magnitude(arr: np.ndarray) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    a = a.reshape(a.shape[0], -1)
    return np.linalg.norm(a, axis=1) if a.shape[1] > 1 else a[:, 0]


def _scaled_unit(name: str, big: float) -> tuple[str, float]:
    """A prefixed SI unit for values up to ``big`` (Pa -> MPa, N -> kN) and the factor into it."""
    if name in ("Pa", "N", "N m"):
        for scale, prefix in _PREFIXES:
            if big >= scale:
                return prefix + name, 1.0 / scale
    return name, 1.0


def _label(field: str, values: np.ndarray, vector: bool, units: str | None = None) -> tuple[str, float]:
    """Scalar-bar title with units, and the factor that brings the values into them."""
    name, factor = _scaled_unit(unit(FIELD_DIMENSIONS.get(field, ""), units),
                                float(np.max(np.abs(values))) if values.size else 0.0)
    title = _TITLES.get(field, field.replace("_", " "))
    title = f"{title} magnitude" if vector else title
    # parentheses, not brackets: VTK's text renderer takes [..] and |..| for markup
    return (f"{title} ({name})" if name else title), factor


def _model_size(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) or 1.0


def _free_rank(T, idx: np.ndarray) -> int:
    """How many independent motions the coordinates idx keep under the condensation q = base + T z."""
    block = T[idx]
    return 0 if block.nnz == 0 else int(np.linalg.matrix_rank(block.toarray()))


def supports(model, q: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The held nodes as (kind, position, beam tangent), read from the model's condensation: "pin" where r is
    fixed, "clamp" where the section's turning is held too (r_y and r_z fixed; a cable: r_x kept to its length)."""
    T = model.condensation().T.tocsr()
    out = []
    for b in model.beams:
        for node in range(b.nodes):
            d = model.dofs(b, node)
            if _free_rank(T, d["r"]) > 0:
                continue
            if "r_y" in d:
                held = _free_rank(T, np.concatenate([d["r_y"], d["r_z"]])) == 0
            else:
                held = _free_rank(T, d["r_x"]) <= 1
            t = np.asarray(q)[d["r_x"]]
            out.append(("clamp" if held else "pin", np.asarray(q)[d["r"]].copy(), t / (np.linalg.norm(t) or 1.0)))
    return out


def point_loads(model, q: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The point loads as (kind, position in state q, vector): "force" or "moment"."""
    out = []
    for p in model.point_loads:
        where = model.position(q, p.beam, float(p.s), p.y, p.z)
        out.append(("moment" if p.moment else "force", where, np.asarray(p.vector, dtype=float)))
    return out


def _fmt_load(kind: str, magnitude: float, units: str | None) -> str:
    name, factor = _scaled_unit(unit("force*length" if kind == "moment" else "force", units), magnitude)
    return f"{'M' if kind == 'moment' else 'F'} = {magnitude * factor:.3g}{' ' + name if name else ''}"


def _below(t: np.ndarray) -> np.ndarray:
    """A unit vector normal to t, as close to -z as possible (supports drawn "below" the beam)."""
    down = np.array([0.0, 0.0, -1.0]) if abs(t[2]) < 0.9 else np.array([-1.0, 0.0, 0.0])
    v = down - (down @ t) * t
    return v / np.linalg.norm(v)


def _add_glyphs(plotter, pv, model, q: np.ndarray, size: float, section: float, load_factor: float,
                units: str | None) -> None:
    """Supports (cubes: clamps, cones: pins) and loads (arrows: forces, double-headed arrows: moments) at
    their points in state q; arrows are of one length (a fifth of the model) and labelled with their size."""
    for kind, x, t in supports(model, q):
        a = max(3.0 * section, 0.04 * size)
        if kind == "clamp":
            plotter.add_mesh(pv.Cube(center=x, x_length=a, y_length=a, z_length=a), color=_SUPPORT)
        else:
            n = _below(t)
            plotter.add_mesh(pv.Cone(center=x + 0.5 * a * n, direction=-n, height=a, radius=0.5 * a),
                             color=_SUPPORT)
    points, labels = [], []
    length = 0.2 * size
    for kind, x, v in point_loads(model, q):
        mag = float(np.linalg.norm(v)) * load_factor
        if mag == 0.0:
            continue
        e = v / np.linalg.norm(v)
        if kind == "force":
            # the arrow ends at the point it pushes
            plotter.add_mesh(pv.Arrow(start=x - length * e, direction=e, scale=length, tip_length=0.25,
                                      tip_radius=0.1, shaft_radius=0.04), color=_FORCE)
            points.append(x - length * e)
        else:
            # the moment vector, a double-headed arrow from the point (right-hand rule)
            plotter.add_mesh(pv.Arrow(start=x, direction=e, scale=length, tip_length=0.2, tip_radius=0.09,
                                      shaft_radius=0.035), color=_MOMENT)
            plotter.add_mesh(pv.Cone(center=x + 0.72 * length * e, direction=e, height=0.2 * length,
                                     radius=0.09 * length), color=_MOMENT)
            points.append(x + length * e)
        labels.append(_fmt_load(kind, mag, units))
    if points:
        plotter.add_point_labels(np.array(points), labels, font_size=14, text_color="black", shape=None,
                                 show_points=False, always_visible=True)


def _camera(plotter, points: np.ndarray) -> None:
    """Look at a (nearly) planar shape along the normal of its plane, turned a little to show depth;
    isometric otherwise."""
    c = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(c, full_matrices=False)
    if sv.size == 3 and sv[2] < 0.05 * sv[0]:
        n = vt[2]
        # from the side of -y, or +x, or +z: the usual front views
        if abs(n[1]) >= max(abs(n[0]), abs(n[2])):
            n = -n if n[1] > 0 else n
        else:
            n = n if n[np.argmax(np.abs(n))] > 0 else -n
        up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
        plotter.camera_position = [tuple(points.mean(axis=0) + n), tuple(points.mean(axis=0)), tuple(up)]
        plotter.camera.azimuth = 0.0
        plotter.camera.Azimuth(20.0)
        plotter.camera.Elevation(15.0)
    else:
        plotter.view_isometric()
    plotter.reset_camera()


def _save(plotter, target: Path) -> Path:
    with atomic_path(target, suffix=".tmp.png") as tmp:
        plotter.screenshot(str(tmp))
        if not tmp.is_file() or tmp.stat().st_size == 0:
            raise RuntimeError("pyvista produced no image")
    return target


def _pyvista():
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - pyvista is a dependency
        raise RuntimeError("pictures need pyvista, which could not be imported") from exc
    return pv


def _section_size(model) -> float:
    return max(float(np.ptp(b.section.outline(16), axis=0).max()) for b in model.beams)


def _peak_numbers(model, tube, units: str | None) -> str:
    """The largest displacement of the tubes and where: 'max displacement 0.912 m (arm, s = 1 m)'."""
    u = _magnitude(tube.point_data["displacement"])
    i = int(np.argmax(u))
    beam = model.beams[int(tube.point_data["beam_id"][i])].name
    length = unit("length", units)
    length = f" {length}" if length else ""
    return f"max displacement {u[i]:.4g}{length} ({beam}, s = {float(tube.point_data['s'][i]):.4g}{length})"


def state_picture(model, q: np.ndarray, path: str | os.PathLike[str], *, title: str | None = None,
                  numbers: str | None = None, note: str | None = None, field: str | None = None,
                  q_ref: np.ndarray | None = None,
                  load_factor: float = 1.0, glyphs: bool = True, per_element: int = 8,
                  units: str | None = None, window_size: tuple[int, int] = (1200, 800), forces=None,
                  shown: StateSamples | None = None) -> Path:
    """PNG of the tubes in state q over a faint ghost of the reference shape ``q_ref`` (default: the model's),
    coloured by the point field ``field`` (default: ``default_field``; vectors and tensors by magnitude) with a
    scalar bar in its units, an axes triad, supports and point loads (scaled by ``load_factor``) as glyphs, and
    a title: ``title`` over ``note`` and ``numbers`` (default: the largest displacement). Units are named where
    ``units`` declares a system ('SI', 'mm-N-t-s'). Raises RuntimeError if pyvista cannot render, ValueError for
    a field the tubes do not carry. ``forces``: the state's ``resultants.Resultants`` (shared with the other
    writers of the state, so that its section forces are computed once); ``shown``: the state's samples (shared
    with its other writers, so that it is sampled once)."""
    pv = _pyvista()
    q_ref = model.reference_state() if q_ref is None else np.asarray(q_ref, dtype=float)
    tube = merge_meshes([tube_mesh(s) for s in state_samples(model, q, per_element, forces, shown)])
    ghost = merge_meshes([tube_mesh(sample(model, q_ref, b, per_element, resultants=False)) for b in model.beams])
    field = field or default_field(tube.point_data)
    if field not in tube.point_data:
        raise ValueError(f"field must be one of the tubes' point fields {sorted(tube.point_data)}, got {field!r}")
    raw = np.asarray(tube.point_data[field])
    values = _magnitude(raw)
    label, factor = _label(field, values, raw.reshape(raw.shape[0], -1).shape[1] > 1, units)
    lo, hi = float(values.min() * factor), float(values.max() * factor)
    if hi <= lo:
        pad = max(abs(lo), 1.0) * 1e-6
        lo, hi = lo - pad, hi + pad
    points = np.concatenate([tube.points, ghost.points])
    size = _model_size(points)
    target = Path(path)
    with offscreen_plotter(pv, "picture", target, window_size, border=False) as plotter:
        plotter.add_mesh(pv.from_meshio(ghost), color=_GHOST, opacity=0.2, smooth_shading=False)
        grid = pv.from_meshio(tube)
        grid.point_data[label] = values * factor
        plotter.add_mesh(grid, scalars=label, clim=(lo, hi), cmap=_TUBE_CMAP, smooth_shading=False,
                         scalar_bar_args={"title": label, "color": "black", "fmt": "%.3g", "vertical": False,
                                          "position_x": 0.3, "position_y": 0.04, "height": 0.08, "width": 0.4,
                                          "title_font_size": 16, "label_font_size": 14})
        if glyphs:
            _add_glyphs(plotter, pv, model, q, size, _section_size(model), load_factor, units)
        numbers = _peak_numbers(model, tube, units) if numbers is None else numbers
        text = "\n".join(t for t in (title, ", ".join(t for t in (note, numbers) if t)) if t)
        if text:
            plotter.add_text(text, position="upper_edge", font_size=12, color="black")
        plotter.add_axes(color="black", line_width=3, viewport=(0.0, 0.0, 0.22, 0.3))
        _camera(plotter, points)
        _save(plotter, target)
    return target


def mode_columns(shapes, n: int) -> np.ndarray:
    """Mode shapes as the columns of an (n, k) array, whichever way round they were given."""
    S = np.asarray(shapes, dtype=float)
    return S if S.shape[0] == n else S.T


def scaled_mode(model, q: np.ndarray, shape: np.ndarray, size: float) -> np.ndarray:
    """q plus the mode ``shape`` scaled so that its largest nodal displacement is a tenth of ``size`` (the model's
    extent): how the mode grid and the scene's mode series show a shape."""
    r = np.concatenate([model.beam_state(shape, b).reshape(b.nodes, -1)[:, :3] for b in model.beams])
    amp = float(np.max(np.linalg.norm(r, axis=1))) or 1.0
    return q + 0.1 * float(size) / amp * shape


def modes_picture(model, q: np.ndarray, shapes: np.ndarray, labels: Sequence[str], path: str | os.PathLike[str],
                  *, count: int = 6, window_size: tuple[int, int] = (1500, 900)) -> Path:
    """PNG grid of the first ``count`` mode shapes (columns of ``shapes`` (n, k), each scaled so that its
    largest nodal displacement is a tenth of the model) over the ghost of the state q they are about, each
    coloured by its displacement relative to its largest and titled by ``labels`` (e.g. 'mode 1: 8.2 Hz')."""
    pv = _pyvista()
    S = mode_columns(shapes, model.n)
    k = min(int(count), S.shape[1])
    if k < 1:
        raise ValueError("modes_picture needs at least one mode shape")
    rows = 1 if k <= 3 else 2
    cols = math.ceil(k / rows)
    # shapes scaled to a tenth of the model have no stresses worth showing: displacements only
    ghost = merge_meshes([tube_mesh(sample(model, q, b, resultants=False)) for b in model.beams])
    size = _model_size(ghost.points)
    target = Path(path)
    with offscreen_plotter(pv, "mode grid", target, window_size, shape=(rows, cols), border=False) as plotter:
        for i in range(k):
            qi = scaled_mode(model, q, S[:, i], size)
            tube = merge_meshes([tube_mesh(sample(model, qi, b, resultants=False)) for b in model.beams])
            plotter.subplot(i // cols, i % cols)
            plotter.add_mesh(pv.from_meshio(ghost), color=_GHOST, opacity=0.25)
            grid = pv.from_meshio(tube)
            u = _magnitude(tube.point_data["displacement"] - ghost.point_data["displacement"])
            grid.point_data["relative amplitude"] = u / (u.max() or 1.0)
            plotter.add_mesh(grid, scalars="relative amplitude", clim=(0.0, 1.0), cmap=_TUBE_CMAP,
                             show_scalar_bar=i == k - 1,
                             scalar_bar_args={"title": "relative amplitude", "color": "black", "fmt": "%.1f"})
            plotter.add_text(str(labels[i]) if i < len(labels) else f"mode {i + 1}", position="upper_edge",
                             font_size=11, color="black")
            plotter.add_axes(color="black", line_width=2)
            _camera(plotter, np.concatenate([tube.points, ghost.points]))
        _save(plotter, target)
    return target


def _axis(name: str, unit_name: str) -> str:
    return f"{name} [{unit_name}]" if unit_name else name


def _figure():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise RuntimeError("plots need matplotlib (pip install matplotlib)") from exc
    return plt


def _save_figure(plt, fig, path: str | os.PathLike[str], dpi: int = 110) -> Path:
    target = Path(path)
    try:
        with atomic_path(target, suffix=".tmp.png") as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)
    return target


def section_forces_plot(model, q: np.ndarray, path: str | os.PathLike[str], *, title: str | None = None,
                        units: str | None = None, per_element: int = 8, load_factor: float | None = 1.0,
                        forces=None) -> Path:
    """PNG of the section forces of every beam against s (``resultants.section_forces``): one panel for the
    forces N, Q2, Q3 and one for the moments T, M2, M3 (lines: method 'stress'; dots: the nodal equilibrium
    values for the loads times ``load_factor``, none for None). ``forces``: the state's ``resultants.Resultants``
    (shared with the other writers of the state, so that its section forces are computed once)."""
    plt = _figure()
    forces = of_state(model, q, forces)
    data = [(b.name, forces.section_forces(b, default_stations(b, per_element))) for b in model.beams]
    u = unit_names(units, UNITS)
    fig, (ax_f, ax_m) = plt.subplots(2, 1, sharex=True, figsize=(8, 6), constrained_layout=True)
    styles = {"N": "-", "Q2": "--", "Q3": ":", "T": "-", "M2": "--", "M3": ":"}
    for name, sf in data:
        label = f"{name}: " if len(data) > 1 else ""
        nodal = None if load_factor is None else forces.nodal(name, load_factor)
        for ax, keys in ((ax_f, ("N", "Q2", "Q3")), (ax_m, ("T", "M2", "M3"))):
            for k in keys:
                (line,) = ax.plot(sf.s, sf[k], styles[k], label=f"{label}{k}")
                if nodal is not None:
                    ax.plot(nodal.s, nodal[k], "o", ms=3, color=line.get_color())
    ax_f.set_ylabel(f"force [{u['N']}]")
    ax_m.set_ylabel(f"moment [{u['M2']}]")
    ax_m.set_xlabel(f"s [{u['s']}]")
    for ax in (ax_f, ax_m):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, ncol=3)
    note = "lines: from the stresses" + ("; dots: nodal equilibrium (member end forces)" if load_factor is not None else "")
    fig.suptitle(f"{title or 'section forces'}\n{note}", fontsize=10)
    return _save_figure(plt, fig, path, dpi=100)


def _moving_points(model, states: Sequence[np.ndarray], q_ref: np.ndarray, extra=()) -> dict[str, np.ndarray]:
    """Displacement histories (N, 3) of the beam ends and the given (label, beam, where) points that move."""
    points = [(f"{b.name} {w}", b, w) for b in model.beams for w in ("start", "end")] + list(extra)
    out: dict[str, np.ndarray] = {}
    for label, b, w in points:
        x0 = model.position(q_ref, b, w)
        u = np.array([model.position(q, b, w) - x0 for q in states])
        if np.max(np.abs(u), initial=0.0) > 0.0 and label not in out:
            out[label] = u
    return out


def load_path_plot(model, states: Sequence[np.ndarray], load_factors: Sequence[float],
                   path: str | os.PathLike[str], *, title: str | None = None,
                   q_ref: np.ndarray | None = None, points=(), units: str | None = None) -> Path:
    """PNG of the load factor against the displacement of the point that moves most (its components and
    magnitude) and of the other moving beam ends and ``points`` ((label, beam, where), e.g. load points),
    with the reference state at load factor 0 as the first point."""
    plt = _figure()
    q_ref = model.reference_state() if q_ref is None else q_ref
    lam = np.concatenate([[0.0], np.asarray(load_factors, dtype=float)])
    u = {k: np.vstack([np.zeros(3), v]) for k, v in _moving_points(model, states, q_ref, points).items()}
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    if u:
        main = max(u, key=lambda k: float(np.linalg.norm(u[k][-1])))
        for c, name in enumerate("xyz"):
            if np.max(np.abs(u[main][:, c])) > 1e-12 * np.max(np.abs(u[main])):
                ax.plot(u[main][:, c], lam, "--", lw=1.2, label=f"{main}: u_{name}")
        ax.plot(np.linalg.norm(u[main], axis=1), lam, "o-", ms=3, lw=2, color="black", label=f"{main}: |u|")
        for k in [k for k in u if k != main][:4]:
            ax.plot(np.linalg.norm(u[k], axis=1), lam, "-", lw=1, label=f"{k}: |u|")
        ax.legend(fontsize=8, loc="best")
    ax.axvline(0.0, color="0.8", lw=0.8)
    ax.set_xlabel(_axis("displacement", unit("length", units)))
    ax.set_ylabel("load factor")
    ax.set_title(title or "load path", fontsize=10)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save_figure(plt, fig, path)


def motion_plot(model, times: np.ndarray, states: Sequence[np.ndarray], energy: Mapping[str, np.ndarray],
                path: str | os.PathLike[str], *, title: str | None = None, units: str | None = None) -> Path:
    """PNG of a motion: the energies against time (top; the total's drift in the legend) and the displacement
    components of the beam end that moves most (bottom)."""
    plt = _figure()
    t = np.asarray(times, dtype=float)
    energy_unit = unit("energy", units)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.0, 6.4), sharex=True)
    for k, v in energy.items():
        v = np.asarray(v, dtype=float)
        if v.size == t.size and np.any(v):
            drift = f"{v[-1] - v[0]:+.3g}{' ' + energy_unit if energy_unit else ''}"
            label = k if k != "total" else f"total (drift {drift})"
            ax1.plot(t, v, lw=2 if k == "total" else 1.2, color="black" if k == "total" else None, label=label)
    ax1.set_ylabel(_axis("energy", energy_unit))
    ax1.legend(fontsize=8, loc="best")
    ax1.grid(True, alpha=0.3)
    ax1.set_title(title or "motion", fontsize=10)
    u = _moving_points(model, states, model.reference_state())
    if u:
        main = max(u, key=lambda k: float(np.max(np.linalg.norm(u[k], axis=1))))
        for c, name in enumerate("xyz"):
            ax2.plot(t, u[main][:, c], lw=1.2, label=f"u_{name}")
        ax2.set_title(f"displacement of {main}", fontsize=9)
        ax2.legend(fontsize=8, loc="best")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel(_axis("displacement", unit("length", units)))
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save_figure(plt, fig, path)


def animation_gif(model, states: Sequence[np.ndarray], times: Sequence[float], path: str | os.PathLike[str], *,
                  frames: int = 24, title: str | None = None, window_size: tuple[int, int] = (480, 360),
                  duration_s: float = 3.0, units: str | None = None) -> Path | None:
    """Animated GIF of at most ``frames`` equally spaced states (fixed camera over the whole motion, coloured
    by the displacement magnitude on one scale). Returns None, writing nothing, where Pillow is missing."""
    try:
        from PIL import Image
    except ImportError:
        return None
    pv = _pyvista()
    n = len(states)
    if n == 0:
        return None
    pick = np.unique(np.linspace(0, n - 1, min(int(frames), n)).round().astype(int))
    tubes = [merge_meshes([tube_mesh(sample(model, states[i], b, 4, resultants=False)) for b in model.beams])
             for i in pick]
    u = [_magnitude(m.point_data["displacement"]) for m in tubes]
    hi = max(float(v.max()) for v in u) or 1.0
    points = np.concatenate([m.points for m in tubes])
    images = []
    name = _label("displacement", np.zeros(1), True, units)[0]
    with offscreen_plotter(pv, "animation", path, window_size, border=False) as plotter:
        # one actor whose points and values change: a frame costs one render
        grid = pv.from_meshio(tubes[0])
        grid.point_data[name] = u[0]
        plotter.add_mesh(grid, scalars=name, clim=(0.0, hi), cmap=_TUBE_CMAP,
                         scalar_bar_args={"color": "black", "fmt": "%.3g"})
        plotter.add_axes(color="black", line_width=2)
        # the camera sees the union of all frames
        plotter.add_mesh(pv.PolyData(points), opacity=0.0)
        _camera(plotter, points)
        text = plotter.add_text(" ", position="upper_edge", font_size=10, color="black")
        for i, m, v in zip(pick, tubes, u):
            grid.points = m.points
            grid.point_data[name] = v
            text.SetText(7, f"{title + ': ' if title else ''}t = {float(times[i]):.4g} s")
            images.append(Image.fromarray(plotter.screenshot(return_img=True)))
    target = Path(path)
    with atomic_path(target, suffix=".tmp.gif") as tmp:
        images[0].save(tmp, save_all=True, append_images=images[1:], loop=0,
                       duration=max(20, int(1000 * duration_s / len(images))))
    return target
