"""Which member of the element family runs a scene's beam, and why (the scene key ``beams[i].element``).

"simulate only the effects a scene calls for", taken to the element: ``element = "auto"`` runs a beam on the
gradient-deficient cable (r, r_x: 12 coordinates per element instead of 24, axial strain and bending only) when the
scene calls for neither shear, torsion nor section deformation, and on the beam element of ``order`` otherwise.
The scene calls for them unless all of these hold (the first that fails is the reason given):

- the structural energy (eq. 27) with ``shear``, ``torsion`` and ``section_deformation`` switched off: then the
  energy is axial strain and bending of the centre line, which is what the cable carries (the continuum energy
  always has shear, torsion and section deformation in it);
- a straight beam of the cubic order (the cable takes a straight reference only) with an isotropic section
  (I_y = I_z: without a section frame the cable has one bending stiffness);
- no load that twists or deforms the section: no moment on the beam with a component along its axis, no force off
  the centre line (y, z);
- no support that holds a section vector (prescribe r_y, r_z) and no connection to another beam (a joint passes
  section vectors);
- no explicit ``rotary_inertia = true`` in a modal or dynamic analysis (the cable has none: its frequencies are
  those of Euler-Bernoulli theory, without the Rayleigh correction of order (r_g / L)^2).

``element = "cable"`` asks for the cable regardless (the beam must still be straight and isotropic); ``"beam"``, the
default, keeps the element of ``order``.
"""
from __future__ import annotations

import numpy as np

from ..fe.element import family



def choose(scene, index: int) -> tuple[str, str]:
    """(element family name, reason) for ``scene.beams[index]``."""
    spec = scene.beams[index]
    element = getattr(spec, "element", None) or "beam"
    beam_element = family(spec.order).name          # 'cubic' (order 3) or 'quintic' (order 5)
    if element == "cable":
        return "cable", "element = 'cable' in the scene"
    if element == "beam":
        return beam_element, f"element = 'beam' (the default): the {beam_element} beam element of order {spec.order}"
    why = _needs_beam(scene, spec)
    if why:
        return beam_element, f"element = 'auto': kept the {beam_element} beam element, {why}"
    return "cable", ("element = 'auto': the scene calls for neither shear, torsion nor section deformation, so the "
                     "cable (axial strain and bending, 12 coordinates per element) carries all of it")


def _needs_beam(scene, spec) -> str:
    """Why the scene needs the beam element for ``spec`` ('' if the cable carries everything it calls for)."""
    fx = scene.effects
    if fx.elastic != "structural":
        return "the continuum energy has shear, torsion and section deformation in it (use elastic = 'structural')"
    on = [name for name in ("shear", "torsion", "section_deformation") if getattr(fx, name) is not False]
    if on:
        return f"the scene calls for {', '.join(on)} (effects.{on[0]} is on)"
    if family(spec.order).name != "cubic":
        return f"order = {spec.order} asks for the quintic element"
    if spec.kind != "straight":
        return f"the beam is curved ({spec.kind}): the cable takes a straight reference only"
    sec = scene.sections[spec.section]
    if abs(sec.Iy - sec.Iz) > 1e-9 * max(sec.Iy, sec.Iz):
        return f"its section is not isotropic (I_y = {sec.Iy:.4g}, I_z = {sec.Iz:.4g}): two bending planes"
    axis = np.subtract(spec.end, spec.start)
    axis = axis / np.linalg.norm(axis)
    for i, load in enumerate(scene.loads):
        if load.beam != spec.name:
            continue
        if load.kind == "moment" and abs(np.dot(load.vector, axis)) > 1e-12 * np.linalg.norm(load.vector):
            return f"loads[{i}] is a moment with a component along the beam axis (torsion)"
        if load.kind == "force" and (load.y or load.z):
            return f"loads[{i}] acts off the centre line (y, z): it twists or deforms the section"
    for i, s in enumerate(scene.supports):
        if s.beam != spec.name and getattr(s, "to", None) != spec.name:
            continue
        if s.kind == "connect":
            return f"supports[{i}] connects it to another beam (the joint passes section vectors)"
        if s.kind == "prescribe" and s.vector not in ("r", "r_x"):
            return f"supports[{i}] prescribes the section vector {s.vector}"
    if scene.analysis.kind in ("modal", "dynamic") and fx.rotary_inertia is True:
        return "effects.rotary_inertia = true (the cable has no rotary inertia)"
    return ""


def labels(model) -> str:
    """The element label(s) of a model's beams for result files: one label, or 'A + B' for mixed models."""
    seen: list[str] = []
    for b in model.beams:
        if b.family.label not in seen:
            seen.append(b.family.label)
    return " + ".join(seen)
