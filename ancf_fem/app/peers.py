"""Peer drivers for the accuracy-cost studies: the same scene run with Exudyn's ANCF cable and ANCF beam (imported lazily).

Exudyn has no 24-coordinate element. ``ObjectANCFCable`` is the 12-coordinate r, r_x cable (6 coordinates per node; no
shear, no torsion, no rotary inertia); ``ObjectANCFBeam`` is the 18-coordinate r, r_y, r_z beam, linear in x (9 per
node). A scene is translated only where the translation is faithful: one straight beam along a coordinate axis,
clamped or pinned at its start, forces and moments at nodes, gravity; static, modal and dynamic analyses. Anything
else raises ``PeerUnavailable`` with the reason, and the study writes that reason into its table.

The pitfalls of ``shared/reference/PEERS.md`` are followed: the static Newton uses the increment criterion
(``newton.residualMode = 1``), the ANCFBeam's finite-difference Jacobian ``relativeEpsilon = 1e-9``, eigenvalues come from
scipy on Exudyn's mass and stiffness matrices (ANCFBeam's mass matrix is singular), the ANCFBeam's implicit solver runs
with spectral radius 0.6, and a dynamic run whose end point left the physical range is reported as failed, not as a
result.
"""
from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..errors import PeerUnavailable  # noqa: F401  (also importable from ancf_fem.app.peers)

#: peer element name -> (coordinates per node, what it is)
PEER_ELEMENTS = {
    "exudyn-cable": (6, "Exudyn ObjectANCFCable (r, r_x; 12 coordinates per element)"),
    "exudyn-beam": (9, "Exudyn ObjectANCFBeam (r, r_y, r_z; 18 coordinates per element)"),
}


def exudyn_available() -> bool:
    """True when ``import exudyn`` works (the ``peers`` extra: pip install "ancf-fem[peers]")."""
    try:
        _exudyn()
    except PeerUnavailable:
        return False
    return True


def _exudyn():
    try:
        import exudyn
        import exudyn.itemInterface as items
    except ImportError as exc:
        raise PeerUnavailable('Exudyn is not installed: pip install "ancf-fem[peers]" (or pip install exudyn)') \
            from exc
    return exudyn, items


# ---- what the translation needs from the scene ---------------------------------------------------------------
class _Case:
    """The parts of a scene dict (TOML layout) that a peer can reproduce, checked; PeerUnavailable otherwise."""

    def __init__(self, scene: dict, element: str) -> None:
        if element not in PEER_ELEMENTS:
            raise ValueError(f"element must be one of {', '.join(PEER_ELEMENTS)}, got {element!r}")
        self.element = element
        beams = scene.get("beams", [])
        if len(beams) != 1 or beams[0].get("kind") != "straight" or beams[0].get("nodes") is not None:
            raise PeerUnavailable("the peer driver translates one straight, uniformly meshed beam only")
        b = beams[0]
        self.beam = b["name"]
        self.start = np.asarray(b["start"], float)
        self.end = np.asarray(b["end"], float)
        self.L = float(np.linalg.norm(self.end - self.start))
        self.axis = (self.end - self.start) / self.L
        if np.max(np.abs(self.axis)) < 1.0 - 1e-12:
            raise PeerUnavailable("the peer driver needs a beam along a coordinate axis")
        self.elements = int(b["elements"])
        mat = scene["materials"][b["material"]]
        self.E, self.rho = float(mat["E"]), float(mat["rho"])
        self.G = float(mat["G"]) if mat.get("G") is not None else self.E / (2.0 * (1.0 + float(mat["nu"])))
        self.nu = self.E / (2.0 * self.G) - 1.0
        self.section = _section_properties(scene["sections"][b["section"]], self.nu)
        self.supports = scene.get("supports", [])
        if len(self.supports) > 1 or any(s["kind"] not in ("clamp", "pin") or s["at"] not in ("start", 0.0)
                                         for s in self.supports):
            raise PeerUnavailable("the peer driver supports one clamp or pin at the start of the beam")
        self.support = self.supports[0]["kind"] if self.supports else None
        self.loads = []
        for ld in scene.get("loads", []):
            if ld["kind"] == "line_load" or ld.get("y") or ld.get("z"):
                raise PeerUnavailable("line loads and off-centre forces are not translated")
            s = self.L if ld["at"] == "end" else 0.0 if ld["at"] == "start" else float(ld["at"])
            node = s / self.L * self.elements
            if abs(node - round(node)) > 1e-9:
                raise PeerUnavailable(f"a load at s = {s:g} is not at a node")
            self.loads.append((ld["kind"], int(round(node)), np.asarray(ld["vector"], float)))
        effects = scene.get("effects", {})
        self.gravity = None if effects.get("gravity") is None else np.asarray(effects["gravity"], float)
        self.analysis = dict(scene.get("analysis", {"kind": "static"}))
        self.kind = self.analysis.get("kind", "static")
        if self.kind not in ("static", "modal", "dynamic"):
            raise PeerUnavailable(f"analysis kind {self.kind!r} is not translated (static, modal, dynamic are)")
        if self.kind == "modal" and self.analysis.get("prestressed"):
            raise PeerUnavailable("prestressed modes are not translated")
        if element == "exudyn-cable":
            Iy, Iz = self.section["Iy"], self.section["Iz"]
            if abs(Iy - Iz) > 1e-12 * max(Iy, Iz):
                raise PeerUnavailable("ObjectANCFCable has one bending stiffness: the section must have Iy = Iz")
            if any(k == "moment" for k, _, _ in self.loads) and self.kind != "static":
                raise PeerUnavailable("ObjectANCFCable takes a moment only in statics here")

    @property
    def per_node(self) -> int:
        return PEER_ELEMENTS[self.element][0]

    @property
    def n_coordinates(self) -> int:
        return self.per_node * (self.elements + 1)


def _section_properties(sec: dict, nu: float) -> dict:
    kind = sec["kind"]
    if kind == "rectangle":
        w, h = float(sec["width"]), float(sec["height"])
        A, Iy, Iz = w * h, w * h ** 3 / 12.0, h * w ** 3 / 12.0
        b, t = max(w, h), min(w, h)
        n = np.arange(1, 40, 2)
        J = b * t ** 3 / 3.0 * (1.0 - 192.0 / math.pi ** 5 * t / b * np.sum(np.tanh(n * math.pi * b / (2 * t)) / n ** 5))
        k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
    elif kind == "circle":
        d = float(sec["diameter"])
        A, Iy = math.pi * d ** 2 / 4.0, math.pi * d ** 4 / 64.0
        Iz, J, k = Iy, 2.0 * Iy, 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    else:
        A, Iy, Iz = float(sec["area"]), float(sec["Iy"]), float(sec["Iz"])
        J = float(sec.get("J") or Iy + Iz)
        k = float(sec.get("shear_factor") or 5.0 / 6.0)
    return {"A": A, "Iy": Iy, "Iz": Iz, "J": float(J), "k": float(k)}


# ---- building the Exudyn system --------------------------------------------------------------------------------
def _build(case: _Case, with_supports: bool = True):
    exu, it = _exudyn()
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n, L, E, sec = case.elements, case.L, case.E, case.section
    le = L / n
    xs = [case.start + case.axis * (L * i / n) for i in range(n + 1)]
    if case.element == "exudyn-cable":
        nodes = [mbs.AddNode(it.NodePointSlope1(referenceCoordinates=list(x) + list(case.axis))) for x in xs]
        objects = [mbs.AddObject(it.ObjectANCFCable(nodeNumbers=[nodes[i], nodes[i + 1]], length=le,
                                                    massPerLength=case.rho * sec["A"], bendingStiffness=E * sec["Iy"],
                                                    axialStiffness=E * sec["A"])) for i in range(n)]
        # clamp: r and the transverse slope components (the axial slope stays free, as for ours: no axial constraint)
        fixed = {"clamp": [0, 1, 2] + [3 + c for c in range(3) if abs(case.axis[c]) < 0.5], "pin": [0, 1, 2]}
    else:
        ey, ez = _section_axes(case.axis)
        nodes = [mbs.AddNode(it.NodePointSlope23(referenceCoordinates=list(x) + list(ey) + list(ez))) for x in xs]
        bs = exu.BeamSection()
        G = case.G
        bs.stiffnessMatrix = np.diag([E * sec["A"], sec["k"] * G * sec["A"], sec["k"] * G * sec["A"], G * sec["J"],
                                      E * sec["Iy"], E * sec["Iz"]])
        bs.massPerLength = case.rho * sec["A"]
        bs.inertia = case.rho * np.diag([sec["Iy"] + sec["Iz"], sec["Iy"], sec["Iz"]])
        objects = [mbs.AddObject(it.ObjectANCFBeam(nodeNumbers=[nodes[i], nodes[i + 1]], length=le, sectionData=bs))
                   for i in range(n)]
        fixed = {"clamp": list(range(9)), "pin": [0, 1, 2]}
    # node 0 is added first: its coordinates are the system's first ODE2 coordinates
    constrained = [] if case.support is None else list(fixed[case.support])
    if with_supports and case.support is not None:
        ground = mbs.AddNode(it.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        mg = mbs.AddMarker(it.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
        for c in fixed[case.support]:
            mc = mbs.AddMarker(it.MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
            mbs.AddObject(it.ObjectConnectorCoordinate(markerNumbers=[mg, mc]))
    for kind, node, vec in case.loads:
        if kind == "force":
            m = mbs.AddMarker(it.MarkerNodePosition(nodeNumber=nodes[node]))
            mbs.AddLoad(it.LoadForceVector(markerNumber=m, loadVector=list(vec)))
        elif case.element == "exudyn-beam":
            m = mbs.AddMarker(it.MarkerNodeRigid(nodeNumber=nodes[node]))
            mbs.AddLoad(it.LoadTorqueVector(markerNumber=m, loadVector=list(vec)))
        else:
            _cable_moment(mbs, it, exu, nodes[node], vec)
    if case.gravity is not None:
        for o in objects:
            m = mbs.AddMarker(it.MarkerBodyMass(bodyNumber=o))
            mbs.AddLoad(it.LoadMassProportional(markerNumber=m, loadVector=list(case.gravity)))
    return exu, mbs, nodes, constrained


def _section_axes(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The section y and z axes of ours for a beam along ``axis``: y = Z x axis (or Y for a vertical beam)."""
    y = np.cross([0.0, 0.0, 1.0], axis)
    if np.linalg.norm(y) < 1e-9:
        y = np.array([0.0, 1.0, 0.0])
    y /= np.linalg.norm(y)
    return y, np.cross(axis, y)


def _cable_moment(mbs, it, exu, node: int, M: np.ndarray) -> None:
    """A dead moment on a cable node, which has no rotation coordinates: the virtual work M . (r_x x d r_x) / |r_x|^2
    as a generalized force on the slope coordinates, evaluated on the current state by a load user function (exact
    for planar bending about the moment axis); its Jacobian comes from Exudyn's numerical load Jacobian."""
    Mv = np.asarray(M, float)

    def component(c: int):
        def load(mbs_, t, _value):
            rx = np.asarray(mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates,
                                               configuration=exu.ConfigurationType.Current))[3:6] + \
                np.asarray(mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates,
                                              configuration=exu.ConfigurationType.Reference))[3:6]
            return float(np.cross(Mv, rx)[c] / (rx @ rx))
        return load

    for c in range(3):
        if np.linalg.norm(Mv) == 0.0:
            return
        m = mbs.AddMarker(it.MarkerNodeCoordinate(nodeNumber=node, coordinate=3 + c))
        mbs.AddLoad(it.LoadCoordinate(markerNumber=m, load=0.0, loadUserFunction=component(c)))


def _settings(exu, case: _Case):
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.show.computationTime = False
    s.show.statistics = False
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.staticSolver.verboseMode = 0
    s.timeIntegration.verboseMode = 0
    s.staticSolver.newton.residualMode = 1          # increments: the residual criterion stalls at EA eps (PEERS.md)
    s.staticSolver.newton.relativeTolerance = 1e-10
    s.staticSolver.newton.maxIterations = 50
    s.staticSolver.computeLoadsJacobian = True
    s.timeIntegration.computeLoadsJacobian = True
    if case.element == "exudyn-beam":
        s.staticSolver.newton.numericalDifferentiation.relativeEpsilon = 1e-9
        s.timeIntegration.newton.numericalDifferentiation.relativeEpsilon = 1e-9
    return s


# ---- running ------------------------------------------------------------------------------------------------
def run_exudyn(scene: dict, element: str, repeats: int = 1, max_repeat_time: float = math.inf) -> dict:
    """Run the scene (dict in the TOML layout) with an Exudyn element; returns the same raw quantities the study
    reads from our runs: ``position`` (static: the first load point; dynamic: the beam's end at t_end), or
    ``bending_hz`` (modal: bending frequencies in Hz, ascending); ``n_coordinates`` (before supports),
    ``wall_time_s`` (median of the repeats: mbs.Assemble plus the solve, or plus the matrices and scipy's
    eigensolver), ``times``, ``note``. PeerUnavailable when the case cannot be translated; RuntimeError when
    Exudyn's solver fails."""
    case = _Case(scene, element)
    times, out = [], None
    t_spent = 0.0
    for _ in range(max(1, int(repeats))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            out, dt = {"static": _static, "modal": _modal, "dynamic": _dynamic}[case.kind](case)
        times.append(dt)
        t_spent += dt
        if t_spent > max_repeat_time:
            break
    out.update(n_coordinates=case.n_coordinates, wall_time_s=float(np.median(times)), times=times,
               element=PEER_ELEMENTS[element][1])
    return out


def _position(exu, mbs, node) -> np.ndarray:
    return np.asarray(mbs.GetNodeOutput(node, exu.OutputVariableType.Position), float)


def _static(case: _Case):
    exu, mbs, nodes, _ = _build(case)
    s = _settings(exu, case)
    s.staticSolver.numberOfLoadSteps = int(case.analysis.get("load_steps", 10))
    t0 = time.perf_counter()
    mbs.Assemble()
    ok = exu.SolveStatic(mbs, s)
    dt = time.perf_counter() - t0
    if not ok:
        raise RuntimeError(f"Exudyn's static solver failed ({case.element}, {case.elements} elements)")
    node = case.loads[0][1] if case.loads else case.elements
    return {"position": _position(exu, mbs, nodes[node]),
            "note": f"load steps: {s.staticSolver.numberOfLoadSteps}"}, dt


def _modal(case: _Case):
    import scipy.linalg as sl

    exu, mbs, nodes, constrained = _build(case, with_supports=False)
    s = _settings(exu, case)
    t0 = time.perf_counter()
    mbs.Assemble()
    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, s)
    n = solver.GetODE2size()
    solver.ComputeMassMatrix(mbs)
    M = np.array(solver.GetSystemMassMatrix())[:n, :n]
    solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=-1, scalarFactor_ODE2_t=0, scalarFactor_ODE1=0)
    K = np.array(solver.GetSystemJacobian())[:n, :n]
    solver.FinalizeSolver(mbs, s)
    free = np.setdiff1d(np.arange(n), constrained)
    Kf, Mf = K[np.ix_(free, free)], M[np.ix_(free, free)]
    Kf, Mf = 0.5 * (Kf + Kf.T), 0.5 * (Mf + Mf.T)
    # M phi = mu K phi (K of a clamped beam is positive definite): a singular M only adds mu = 0
    mu, V = sl.eigh(Mf, Kf)
    dt = time.perf_counter() - t0
    keep = mu > 1e-13 * mu.max()
    lam, V = 1.0 / mu[keep][::-1], V[:, keep][:, ::-1]
    phi = np.zeros((n, V.shape[1]))
    phi[free] = V
    bending = _bending_modes(case, phi, M)
    f = np.sqrt(np.clip(lam[bending], 0.0, None)) / (2.0 * math.pi)
    return {"bending_hz": np.sort(f), "note": "dense scipy eigh on Exudyn's M and K"}, dt


def _bending_modes(case: _Case, phi: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Modes whose kinetic energy is mostly in the transverse translation of the centre line (not axial, torsion,
    or section deformation)."""
    per = case.per_node
    r_idx = np.array([per * i + c for i in range(case.elements + 1) for c in range(3)])
    Mrr = M[np.ix_(r_idx, r_idx)]
    out = []
    for j in range(phi.shape[1]):
        v = phi[:, j]
        total = v @ (M @ v)
        vr = v[r_idx]
        trans = vr @ (Mrr @ vr) / max(total, 1e-300)
        r = vr.reshape(-1, 3)
        along = np.sum((r @ case.axis) ** 2) / max(np.sum(r * r), 1e-300)
        out.append(trans > 0.5 and along < 0.5)
    return np.array(out, dtype=bool)


def _dynamic(case: _Case):
    exu, mbs, nodes, _ = _build(case)
    s = _settings(exu, case)
    t_end, h = float(case.analysis["t_end"]), float(case.analysis["dt"])
    rho = float(case.analysis.get("rho_inf", 0.8))
    integrator = case.analysis.get("integrator", "generalized-alpha")
    if integrator not in ("generalized-alpha", "newmark"):
        raise PeerUnavailable(f"integrator {integrator!r} is not translated (generalized-alpha, newmark are)")
    note = f"generalized-alpha, spectral radius {rho:g}"
    if case.element == "exudyn-beam" and rho > 0.6:
        rho, note = 0.6, "generalized-alpha, spectral radius 0.6 (ANCFBeam needs it, PEERS.md)"
    s.timeIntegration.endTime = t_end
    s.timeIntegration.numberOfSteps = int(round(t_end / h))
    s.timeIntegration.generalizedAlpha.spectralRadius = rho
    s.timeIntegration.generalizedAlpha.useNewmark = integrator == "newmark"
    s.timeIntegration.newton.useModifiedNewton = False
    s.timeIntegration.adaptiveStep = True
    t0 = time.perf_counter()
    mbs.Assemble()
    ok = exu.SolveDynamic(mbs, s)
    dt = time.perf_counter() - t0
    tip = _position(exu, mbs, nodes[-1])
    chord = float(np.linalg.norm(tip - case.start))
    if not ok or not np.all(np.isfinite(tip)):
        raise RuntimeError(f"Exudyn's dynamic solver failed ({case.element}, {case.elements} elements, dt {h:g})")
    if chord > 2.0 * case.L:
        # Exudyn can report success on a run whose energy blew up (PEERS.md): a physical bound on the result
        raise RuntimeError(f"Exudyn reported success but the tip is {chord / case.L:.3g} L from the pin: blown up")
    return {"position": tip, "note": note}, dt
