"""From a model state to files: ANCF field samples per beam, deformed tubes and centre lines as VTK,
JSON results written whole."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..post import kinematics
from ..post.resultants import default_stations
from .atomic import atomic_write
from .vtk_output import BeamSamples, PvdWriter, centreline_mesh, merge_meshes, snapshot_png, tube_mesh, write_vtu


def sample(model, q: np.ndarray, beam, per_element: int = 8, outline_points: int = 32,
           resultants: bool = True, forces=None) -> BeamSamples:
    """The ANCF field of one beam at its stations, with point data for ParaView: displacement, section
    triad [t_s | n_s | b_s], shear measure v (eq. 18), axial stretch |r_x| - 1, Frenet curvature and
    the objective twist rate relative to the reference; with ``resultants`` also the section forces and,
    on the tube surface, the fibre stresses (``ancf_fem.post.resultants.sample_fields``; ``forces``: the state's
    ``resultants.Resultants``, so that every writer of one state computes them once)."""
    b = model.beam(beam)
    s = default_stations(b, per_element)
    qb, q0b = model.beam_state(q, b), b.reference_state()
    f0, f1, f2, f3 = (b.field(qb, s, k) for k in range(4))
    g0, g1 = b.field(q0b, s, 0), b.field(q0b, s, 1)
    r_x = f1["r"]
    if not b.family.has_section:
        return _cable_sample(b, s, f0, f1, f2, f3, g0, g1, outline_points)
    t, n, bb = kinematics.section_triad(f0["r_y"], f0["r_z"])
    frenet = kinematics.frenet_frame(r_x, f2["r"], f3["r"])
    twist = kinematics.torsion_rate(f0["r_y"], f0["r_z"], f1["r_y"], f1["r_z"]) - \
        kinematics.torsion_rate(g0["r_y"], g0["r_z"], g1["r_y"], g1["r_z"])
    data = {
        "section_triad": np.stack([t, n, bb], axis=-1),
        "shear_measure": kinematics.shear_measure(r_x, f0["r_y"], f0["r_z"]),
        "axial_stretch": np.linalg.norm(r_x, axis=1) / np.linalg.norm(g1["r"], axis=1) - 1.0,
        "curvature": np.nan_to_num(frenet.curvature),
        "twist_rate": twist,
    }
    surface = {}
    if resultants:
        from ..post.resultants import sample_fields
        extra = sample_fields(model, q, b, s, outline_points, forces)
        if extra is not None:
            data.update(extra[0])
            surface = extra[1]
    return BeamSamples(name=b.name, s=s, r=f0["r"], r_y=f0["r_y"], r_z=f0["r_z"],
                       outline=b.section.outline(outline_points), point_data=data,
                       displacement=f0["r"] - g0["r"], surface_data=surface)


def _cable_sample(b, s, f0, f1, f2, f3, g0, g1, outline_points: int) -> BeamSamples:
    """A cable's samples: it has no section vectors, so its tubes carry a display frame, rotation-minimizing along
    the deformed centre line (``ancf_fem.energy.cable.frames_along``: the section neither twists nor deforms); the shear
    measure is 1 and the twist rate 0 by construction, the curvature is the Frenet curvature of the centre line."""
    from ..energy.cable import frames_along

    frame = frames_along(b, f0["r"], f1["r"])
    frenet = kinematics.frenet_frame(f1["r"], f2["r"], f3["r"])
    data = {
        "section_triad": frame,
        "shear_measure": np.ones(s.size),
        "axial_stretch": np.linalg.norm(f1["r"], axis=1) / np.linalg.norm(g1["r"], axis=1) - 1.0,
        "curvature": np.nan_to_num(frenet.curvature),
        "twist_rate": np.zeros(s.size),
    }
    return BeamSamples(name=b.name, s=s, r=f0["r"], r_y=frame[..., 1], r_z=frame[..., 2],
                       outline=b.section.outline(outline_points), point_data=data, displacement=f0["r"] - g0["r"])


class StateSamples:
    """The samples of one state q of a model for every writer of it (the tubes and centre lines, the state
    picture, its frame in a load path or time series): each beam's ``sample`` at a number of stations per
    element computed once. ``forces``: the state's ``resultants.Resultants``. ``holds(model, q)``: whether it
    is that state."""

    def __init__(self, model, q: np.ndarray, forces=None) -> None:
        self.model, self.forces = model, forces
        self.q = np.array(q, dtype=float, copy=True)
        self._beams: dict[int, list[BeamSamples]] = {}

    def holds(self, model, q) -> bool:
        q = np.asarray(q)
        return model is self.model and q.shape == self.q.shape and bool(np.array_equal(q, self.q))

    def beams(self, per_element: int) -> list[BeamSamples]:
        """Every beam's samples at ``per_element`` stations per element (with the section forces)."""
        if per_element not in self._beams:
            self._beams[per_element] = [sample(self.model, self.q, b, per_element, forces=self.forces)
                                        for b in self.model.beams]
        return self._beams[per_element]


def state_samples(model, q: np.ndarray, per_element: int = 8, forces=None,
                  shown: StateSamples | None = None) -> list[BeamSamples]:
    """Every beam's ``sample`` of state q: ``shown``'s where it holds that state, else computed."""
    if shown is not None and shown.holds(model, q):
        return shown.beams(per_element)
    return [sample(model, q, b, per_element, forces=forces) for b in model.beams]


def write_state(model, q: np.ndarray, directory, stem: str = "beam", per_element: int = 8,
                forces=None, shown: StateSamples | None = None) -> dict[str, Path]:
    """Write the deformed tubes (``stem_tube.vtu``) and centre lines (``stem_line.vtu``) of all beams
    (``forces``: the state's ``resultants.Resultants``, see ``sample``; ``shown``: the state's samples, shared
    with its other writers)."""
    d = Path(directory)
    samples = state_samples(model, q, per_element, forces, shown)
    tube = merge_meshes([tube_mesh(s) for s in samples])
    line = merge_meshes([centreline_mesh(s) for s in samples])
    return {"tube": write_vtu(d / f"{stem}_tube.vtu", tube), "line": write_vtu(d / f"{stem}_line.vtu", line)}


def write_series(model, states, times, directory, stem: str = "beam", per_element: int = 8,
                 shown: StateSamples | None = None) -> Path:
    """A time series (or mode animation) of deformed tubes as .vtu frames plus a .pvd collection (``shown``:
    the samples of one of the states, shared with its other writers)."""
    with PvdWriter(directory, stem) as pvd:
        for q, t in zip(states, times):
            pvd.add(merge_meshes([tube_mesh(s) for s in state_samples(model, q, per_element, shown=shown)]),
                    float(t))
    return pvd.pvd_path


def write_path(model, states, load_factors, directory, stem: str = "beam", per_element: int = 8,
               reference: bool = True, forces=None, shown: StateSamples | None = None) -> Path:
    """A static load path as a .pvd series of deformed tubes: the reference state at load factor 0 (if
    ``reference``), then one frame per converged step. Every frame carries the point array ``load_factor``.
    The frame time is the load factor where it increases along the path (load stepping); where it does not
    (an arc-length path through a limit point) it is the step number, since ParaView orders frames by time.
    ``forces``: the ``resultants.Resultants`` of one of the states (the final one, shared with the other writers);
    ``shown``: that state's samples."""
    states, lam = list(states), [float(x) for x in load_factors]
    if len(states) != len(lam):
        raise ValueError(f"got {len(states)} states but {len(lam)} load factors")
    if reference:
        states, lam = [model.reference_state()] + states, [0.0] + lam
    increasing = all(b > a for a, b in zip(lam, lam[1:]))
    with PvdWriter(directory, stem) as pvd:
        for i, (q, f) in enumerate(zip(states, lam)):
            mesh = merge_meshes([tube_mesh(s) for s in state_samples(model, q, per_element, forces, shown)])
            mesh.point_data["load_factor"] = np.full(len(mesh.points), f)
            pvd.add(mesh, f if increasing else float(i))
    return pvd.pvd_path


def picture(model, q: np.ndarray, path, title: str | None = None, scalars: str | None = None) -> Path:
    """PNG snapshot of the deformed tubes (pyvista, off-screen)."""
    meshes = [tube_mesh(sample(model, q, b)) for b in model.beams]
    return snapshot_png(meshes, path, title=title, scalars=scalars)


def write_json(path, data: dict) -> Path:
    """Write JSON whole or not at all (temporary file in the same directory, then rename)."""
    return atomic_write(path, lambda fh: fh.write(json.dumps(data, indent=1, default=_jsonable).encode()))


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serializable: {type(x).__name__}")
