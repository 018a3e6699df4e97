"""External loads as items: each load kind owns its generalized force and, where that force depends on the state,
its Jacobian; ``Model.external_force`` sums the items and the nodal section forces
(``ancf_fem.post.resultants.element_loads``) take the same items element by element.

A load acts on one beam and is bound to that beam's discretization ``disc`` (its ``beam``, scikit-fem ``basis``
and global ``element_dofs`` (nel, nd)). It gives its contribution as element blocks,

    ``force(q) -> (elements (k,), F (k, nd))``  on the global coordinates ``disc.element_dofs[elements]``,

and a load that depends on the state (``depends_on_state``: the point moments, whose work follows the current
gradients) also ``jacobian(q) -> (elements (k,), dF/dqe (k, nd, nd))``. A dead load ignores q and computes its
blocks once; the model sums the dead loads once, so they cost nothing per Newton iteration, and a load that is not
there (no moment) adds no work to any evaluation.

The pointwise physics are the forms of ``forms.loads`` and ``forms.cable`` (the consistent vectors of gravity and
line loads, the point-force weights, the point-moment works of docs/elastic_models.md, "Point moments")."""
from __future__ import annotations

import numpy as np

from forms import cable as cable_forms
from forms.loads import (gravity as gravity_form, line_load as line_load_form, point_force_weights,
                         section_moment, tangent_moment)


class Load:
    """One load on one beam (``disc``: the beam's discretization). ``s`` is the reference arc length of a point
    load (None for a distributed one); ``moment`` tells a point moment from a point force."""

    #: whether the force depends on the state (then ``jacobian`` gives its derivative)
    depends_on_state = False
    moment = False
    s: float | None = None

    def __init__(self, disc) -> None:
        self.disc = disc
        self._blocks = None

    @property
    def beam(self):
        return self.disc.beam

    def force(self, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(elements (k,), generalized forces (k, nd)); a dead load computes them once and ignores q."""
        if self._blocks is None:
            self._blocks = self._dead_blocks()
        return self._blocks

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(elements (k,), dF/dqe (k, nd, nd)) of a state-dependent load."""
        raise NotImplementedError(f"{type(self).__name__} is a dead load: its force does not depend on the state")

    def force_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(elements (k,), F (k, nd), dF/dqe (k, nd, nd)) of a state-dependent load in one evaluation."""
        e, F = self.force(q)
        return e, F, self.jacobian(q)[1]

    def add_force(self, f: np.ndarray, q: np.ndarray | None = None) -> None:
        """Add the force to a global vector f (n,)."""
        e, F = self.force(q)
        np.add.at(f, self.disc.element_dofs[e], F)

    def _dead_blocks(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError(type(self).__name__)


class _Distributed(Load):
    """A dead load over every element of the beam: the element vectors of a scikit-fem linear form."""

    def _dead_blocks(self):
        F = self._form().elemental(self.disc.basis, **self._fields()).tolocal()
        return np.arange(F.shape[0]), F

    def _form(self):
        raise NotImplementedError

    def _fields(self) -> dict:
        return {}


class LineLoad(_Distributed):
    """A dead load ``vector`` (force per unit reference length, global axes) on the centre line of a beam:
    Q = int S(x, 0, 0)^T q dx (``forms.loads.line_load``; ``forms.cable.body_load`` on the cable)."""

    def __init__(self, disc, vector: np.ndarray) -> None:
        super().__init__(disc)
        self.vector = np.asarray(vector, dtype=float)

    def _form(self):
        return line_load_form(self.vector) if self.beam.family.has_section else cable_forms.body_load(self.vector)


class Gravity(_Distributed):
    """Gravity ``acceleration`` g (global axes) on a beam as a body force: Q = int rho S^T g dV over the reference
    volume (``forms.loads.gravity``), on the cable rho A g on the centre line (``forms.cable.body_load``)."""

    def __init__(self, disc, acceleration: np.ndarray) -> None:
        super().__init__(disc)
        self.acceleration = np.asarray(acceleration, dtype=float)

    def _form(self):
        b = self.beam
        if not b.family.has_section:
            return cable_forms.body_load(b.material.rho * b.section.area * self.acceleration)
        return gravity_form(b.section, b.material.rho, self.acceleration)

    def _fields(self) -> dict:
        if not self.beam.family.has_section:
            return {}
        return {"q0": self.disc.basis.interpolate(self.beam.reference_state())}


class _Point(Load):
    """A load at the reference arc length s of a beam, acting on the one element ``Beam.shape_at`` gives that
    point (a point on a node: the element that starts there, the last element at the end)."""

    def __init__(self, disc, s: float, vector: np.ndarray) -> None:
        super().__init__(disc)
        self.s = float(s)
        self.vector = np.asarray(vector, dtype=float)
        fam = disc.beam.family
        dofs, N = disc.beam.shape_at(self.s, 0)
        self.element = np.array([dofs[0, 0] // fam.per_node])
        self.N = N[0]
        self.dofs = disc.element_dofs[self.element[0]]


class PointForce(_Point):
    """A dead force ``vector`` (global axes) at the material point (s, y, z): virtual work F . delta r(s, y, z)
    (``forms.loads.point_force_weights``)."""

    def __init__(self, disc, s: float, vector: np.ndarray, y: float = 0.0, z: float = 0.0) -> None:
        super().__init__(disc, s, vector)
        self.y, self.z = float(y), float(z)

    def _dead_blocks(self):
        w = point_force_weights(self.N[None, :], self.beam.family.scalar_columns(), self.y, self.z)[0]
        return self.element, np.outer(w, self.vector).reshape(1, -1)


class PointMoment(_Point):
    """A dead moment ``vector`` (global axes) at a centre-line point. Its generalized force acts through the
    current gradients there (a load stiffness, ``jacobian``); which rotation it works on is the subclass's
    (docs/elastic_models.md, "Point moments")."""

    depends_on_state = True
    moment = True
    y = z = 0.0

    def __init__(self, disc, s: float, vector: np.ndarray) -> None:
        super().__init__(disc, s, vector)
        self.dN = disc.beam.shape_at(self.s, 1)[1][0]
        self.columns = disc.beam.family.scalar_columns()

    def force(self, q: np.ndarray | None = None):
        Q, _ = self._work(self._coordinates(q), False)
        return self.element, Q.reshape(1, -1)

    def jacobian(self, q: np.ndarray):
        _, J = self._work(self._coordinates(q), True)
        return self.element, J[None]

    def force_and_jacobian(self, q: np.ndarray):
        Q, J = self._work(self._coordinates(q), True)
        return self.element, Q.reshape(1, -1), J[None]

    def _coordinates(self, q) -> np.ndarray:
        if q is None:
            raise ValueError(f"{type(self).__name__}: the force of a moment depends on the state; pass q")
        return np.asarray(q)[self.dofs].reshape(self.N.shape[0], 3)

    def _work(self, qe: np.ndarray, jacobian: bool):
        raise NotImplementedError


class SectionMoment(PointMoment):
    """A moment working on the rotation of the polar section frame of (r_y, r_z) (``forms.loads.section_moment``:
    the continuum and the Timoshenko structural model). ``work``: a function with the arguments and results of
    ``forms.loads.section_moment`` that evaluates it (the model passes the compiled closed form,
    ``ancf_fem.energy.moment_kernel.section_moment``; the default is the reference form)."""

    def __init__(self, disc, s: float, vector: np.ndarray, work=section_moment) -> None:
        if not disc.beam.family.has_section:
            raise ValueError(f"beam {disc.beam.name!r} is a cable (no section): its moments work on the tangent "
                             "(TangentMoment)")
        super().__init__(disc, s, vector)
        self.work = work

    def _work(self, qe, jacobian):
        return self.work(self.vector, self.N, self.columns, qe, jacobian)


class TangentMoment(PointMoment):
    """A moment whose bending works on the turn of the tangent and whose torque on the section's spin
    (``forms.loads.tangent_moment``: the Euler-Bernoulli structural variant); on the cable, which has no section,
    the tangent alone (``forms.cable.point_moment``: no torque). ``work``: a function with the arguments and
    results of ``forms.loads.tangent_moment`` that evaluates either (the model passes the compiled closed form,
    ``ancf_fem.energy.moment_kernel.tangent_moment``; the default is the reference form of the element)."""

    def __init__(self, disc, s: float, vector: np.ndarray, work=None) -> None:
        super().__init__(disc, s, vector)
        self.work = work if work is not None else \
            (tangent_moment if disc.beam.family.has_section else _cable_tangent_moment)

    def _work(self, qe, jacobian):
        return self.work(self.vector, self.N, self.dN, self.columns, qe, jacobian)


def _cable_tangent_moment(M, N, dN, columns, qe, jacobian=True):
    """``forms.cable.point_moment`` with the arguments and results of ``forms.loads.tangent_moment``."""
    Q, J = cable_forms.point_moment(M, dN, qe)
    return Q, (J if jacobian else None)


#: the point-moment item of each moment work (``ancf_fem.model.MOMENT_WORK``)
MOMENT_LOADS = {"section": SectionMoment, "tangent": TangentMoment}
