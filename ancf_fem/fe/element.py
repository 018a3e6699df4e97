"""The Shabana-Yakoub 24-coordinate beam element (paper eqs. 1-2) as a scikit-fem element on MeshLine1.

DOF layout (per node, 12 coordinates, node-major as in Chrono's 3243):

    local index  0-2   r     position of the centre line
                 3-5   r_x   dr/dx, axial slope (a physical gradient on any element length)
                 6-8   r_y   dr/dy, section gradient along the section's y axis
                 9-11  r_z   dr/dz, section gradient along the section's z axis

so an element holds 24 coordinates e = [r_A, r_xA, r_yA, r_zA, r_B, r_xB, r_yB, r_zB] and the global
index of coordinate k of mesh node n is ``12 * n + k``.  The field is

    r(x, y, z) = r0(x) + y r_y(x) + z r_z(x),

r0 cubic Hermite in x (from r, r_x), r_y and r_z linear in x: the polynomial of eq. 1 with n = 7.
Written per scalar shape function s = 4 a + k (node a, vector kind k), the local DOF of component c
is ``3 s + c``.

The value of a basis function at a point is the 3x3 matrix [r0 | r_y | r_z]; ``grad`` is its
x-derivative (shape (3, 3, 1, ...)), ``hess`` its second x-derivative.
"""
from __future__ import annotations

import numpy as np
from skfem.element import Element
from skfem.element.discrete_field import DiscreteField
from skfem.refdom import RefLine

#: names of the four nodal vectors, in DOF order
NODAL_VECTORS = ("r", "r_x", "r_y", "r_z")
#: which column of the value matrix [r0 | r_y | r_z] each vector kind feeds
_COLUMN = (0, 0, 1, 2)


def hermite_shape(xi: np.ndarray, length, order: int = 0) -> np.ndarray:
    """The 4 cubic Hermite functions of the centre line (position A, slope A scaled by the length, position B,
    slope B), or their ``order``-th x-derivative, shape (4,) + broadcast shape of ``xi`` and ``length``: the r0
    part of ``scalar_shape`` and all of the cable's."""
    xi, l = np.asarray(xi, dtype=float), np.asarray(length, dtype=float)
    if l.ndim and l.shape != xi.shape:
        xi, l = np.broadcast_arrays(xi, l)
    if order == 0:
        h = [1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, l * (xi**3 - xi**2)]
    elif order == 1:
        h = [(-6 * xi + 6 * xi**2) / l, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / l, 3 * xi**2 - 2 * xi]
    elif order == 2:
        h = [(-6 + 12 * xi) / l**2, (-4 + 6 * xi) / l, (6 - 12 * xi) / l**2, (6 * xi - 2) / l]
    elif order == 3:
        one = np.ones(np.broadcast(xi, l).shape)
        h = [12 / l**3 * one, 6 / l**2 * one, -12 / l**3 * one, 6 / l**2 * one]
    else:
        return np.zeros((4,) + np.broadcast(xi, l).shape)
    return np.array(h)                     # (np.stack's checks cost more than the rows at a few points)


def scalar_shape(xi: np.ndarray, length: np.ndarray, order: int = 0) -> np.ndarray:
    """The 8 scalar shape functions of the element, or their ``order``-th x-derivative.

    ``xi`` in [0, 1] is the reference coordinate, ``length`` the signed element length (broadcast
    with ``xi``).  Returns shape (8,) + broadcast shape, ordered s = 4 a + k: per node a the Hermite
    position function, the Hermite slope function (scaled by the length, so that r_x is dr/dx), and
    the linear function twice (for r_y and r_z).
    """
    h = hermite_shape(xi, length, order)
    xi, l = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(length, dtype=float))
    if order == 0:
        n = [1 - xi, xi]
    elif order == 1:
        one = np.ones_like(xi)
        n = [-one / l, one / l]
    else:
        n = [np.zeros_like(xi)] * 2
    return np.array([h[0], h[1], n[0], n[0], h[2], h[3], n[1], n[1]])


def kron_eye3(A: np.ndarray, into: np.ndarray | None = None) -> np.ndarray:
    """A ⊗ I3 (n, 3 ns, 3 ns) of scalar blocks A (n, ns, ns) in the element ordering 3 s + c (the components of a
    vector coordinate are not coupled: mass, initial-stress matrices); ``into`` (n, 3 ns, 3 ns): added to it in
    place instead (and returned)."""
    n, ns = A.shape[:2]
    out = np.zeros((n, 3 * ns, 3 * ns)) if into is None else into
    v = out.reshape((n, ns, 3, ns, 3))
    if not np.may_share_memory(v, out):                   # a copy (a non-contiguous ``into``): the sum would be lost
        raise ValueError("kron_eye3: into must be a C-contiguous (n, 3 ns, 3 ns) array")
    for c in range(3):
        v[:, :, c, :, c] += A
    return out


def scalar_columns() -> np.ndarray:
    """Column of [r0 | r_y | r_z] fed by each of the 8 scalar shape functions, shape (8,)."""
    return np.array([_COLUMN[s % 4] for s in range(8)])


def _matrix_field(phi: list[np.ndarray], comp: int, col: int) -> tuple[DiscreteField]:
    """A basis function's value [r0 | r_y | r_z] (3, 3, ...) with its first two x-derivatives: the scalar
    shape function and its derivatives ``phi`` in row ``comp`` of column ``col``."""
    value = np.zeros((3, 3) + phi[0].shape)
    grad = np.zeros((3, 3, 1) + phi[0].shape)
    hess = np.zeros((3, 3, 1, 1) + phi[0].shape)
    value[comp, col] = phi[0]
    grad[comp, col, 0] = phi[1]
    hess[comp, col, 0, 0] = phi[2]
    return (DiscreteField(value=value, grad=grad, hess=hess),)


class _ShapeRows:
    """The scalar shape functions of a family member and their first two x-derivatives at the points, [(ns, ...)]
    * 3, computed once per (mapping, points) and kept on the element instance: scikit-fem asks for an element's
    basis functions one at a time (24 calls for the paper's element, each of which needs all of them), so building
    a basis would otherwise evaluate them 24 times."""

    _rows_memo = None

    def _shape_rows(self, fam, mapping, X, xi, length, tind) -> list[np.ndarray]:
        key = (X.tobytes(), None if tind is None else np.asarray(tind).tobytes())
        memo = self._rows_memo
        if memo is None or memo[0] is not mapping or memo[1] != key:
            # the mapping is held, so its identity cannot be reused while it is kept
            memo = self._rows_memo = (mapping, key, [fam.scalar_shape(xi, length, k) for k in range(3)])
        return memo[2]


class ElementBeam3243(_ShapeRows, Element):
    """Shabana-Yakoub ANCF beam: nodal r, r_x, r_y, r_z (12 per node), value [r0 | r_y | r_z]."""

    nodal_dofs = 12
    maxdeg = 3
    refdom = RefLine
    dofnames = [f"{v}^{c}" for v in NODAL_VECTORS for c in (1, 2, 3)]
    doflocs = np.array([[0.0]] * 12 + [[1.0]] * 12)

    def gbasis(self, mapping, X, i, tind=None):
        # signed element length dx/dxi: slopes r_x stay physical gradients on any element length
        s, kind, comp, xi, length = _basis_point(CUBIC, mapping, X, i, tind)
        phi = [rows[s] for rows in self._shape_rows(CUBIC, mapping, X, xi, length, tind)]
        return _matrix_field(phi, comp, _COLUMN[kind])


def vector_index(node: int, vector: str) -> np.ndarray:
    """Global indices (3,) of nodal vector ``vector`` ('r', 'r_x', 'r_y', 'r_z') of mesh node ``node``."""
    if vector not in NODAL_VECTORS:
        raise ValueError(f"vector must be one of {NODAL_VECTORS}, got {vector!r}")
    k = NODAL_VECTORS.index(vector)
    return 12 * int(node) + 3 * k + np.arange(3)


# ---- the element family: cubic (above) and quintic centre line ---------------------------------------
# Quintic Hermite functions on [0, 1] (value, slope, second slope at xi = 0, then at xi = 1), as ascending
# polynomial coefficients in xi; the slope functions carry l, the curvature functions l^2.
_QUINTIC = np.array([[1, 0, 0, -10, 15, -6],
                     [0, 1, 0, -6, 8, -3],
                     [0, 0, 0.5, -1.5, 1.5, -0.5],
                     [0, 0, 0, 10, -15, 6],
                     [0, 0, 0, -4, 7, -3],
                     [0, 0, 0, 0.5, -1, 0.5]], dtype=float)
_CUBIC = np.array([[1, 0, -3, 2], [0, 1, -2, 1], [0, 0, 3, -2], [0, 0, -1, 1]], dtype=float)


class Family:
    """One member of the element family and the facts every layer asks of it: the nodal vectors, the column of
    [r0 | r_y | r_z] each feeds, its derivative order at the node, the scalar shape functions (s = nvec a + k, local
    DOF 3 s + c), the position functions (the scalar functions whose coefficients are positions: a rigid
    translation moves only those) and the reduced axial rules of the structural energy's shear and section terms.

    ``order`` 3: the paper's element (r, r_x, r_y, r_z; cubic r0, linear r_y, r_z; 12 coordinates per node).
    ``order`` 5: quintic Hermite r0 from r, r_x, r_xx and cubic Hermite r_y, r_z from r_y, r_yx, r_z, r_zx
    (21 coordinates per node, 14 scalar functions).
    ``name`` 'cable': the gradient-deficient cable (r, r_x; cubic Hermite r0 only, 6 coordinates per node; Gerstmayr
    & Shabana 2006): no section vectors, so no shear, torsion or section deformation (``has_section`` False)."""

    def __init__(self, order: int, vectors, columns, derivatives, name: str, label: str,
                 shear_rules=None, section_rule=None, structural: bool = True) -> None:
        self.order = order
        self.name = name
        self.label = label                     # what result files call the element
        self.nodal_vectors = tuple(vectors)
        self.columns = tuple(columns)
        self.derivatives = tuple(derivatives)
        self.nvec = len(self.nodal_vectors)
        self.ns = 2 * self.nvec
        self.per_node = 3 * self.nvec
        self.element_dofs = 2 * self.per_node
        self.positions = (0, self.nvec)        # the two position functions (translation: they sum to 1)
        self._scalar_columns = np.array([self.columns[s % self.nvec] for s in range(self.ns)])
        self._scalar_columns.flags.writeable = False
        self.has_section = "r_y" in self.nodal_vectors
        # the x-derivatives of r, r_y, r_z at the node (the quintic member's r_xx, r_yx, r_zx; none on the others)
        self.curvature_vectors = tuple(v for v in self.nodal_vectors if v.endswith("x") and v != "r_x")
        # elastic='structural' takes this member: the linked shear interpolation of ancf_fem.energy.structural is derived
        # for the paper's element (the cable has its own axial-and-bending energy); on the quintic element it would
        # leave the section's tilt rates r_yx.e_x, r_zx.e_x without stiffness (4 zero-energy modes per element)
        self.structural = bool(structural)
        # reduced axial rules (kind, points) of the structural energy: shear (main, stabilizing share) and the
        # section penalty; one polynomial degree more in the section vectors (quintic) takes two more points
        self.shear_rules = shear_rules
        self.section_rule = section_rule

    def __repr__(self) -> str:
        return f"Family({self.name!r}, order={self.order}, nodal_vectors={self.nodal_vectors})"

    def index(self, vector: str) -> int:
        if vector not in self.nodal_vectors:
            raise ValueError(f"the {self.name} element has no nodal vector {vector!r} (its vectors: "
                             f"{', '.join(self.nodal_vectors)})")
        return self.nodal_vectors.index(vector)

    def scalar_columns(self) -> np.ndarray:
        return self._scalar_columns

    def position_rows(self, nodes: int) -> np.ndarray:
        """Indices of the position coordinates' scalar rows (one per node) in a beam's coordinates taken three at a
        time (the rows of Mhat in M = Mhat x I3): node a's position is row nvec a."""
        return self.nvec * np.arange(int(nodes))

    def scalar_shape(self, xi, length, order: int = 0) -> np.ndarray:
        """The ns scalar shape functions (or their ``order``-th x-derivative), shape (ns,) + broadcast shape."""
        if self.name == "cubic":
            return scalar_shape(xi, length, order)
        if self.name == "cable":
            return hermite_shape(xi, length, order)                  # the Hermite part of the paper's element
        xi, l = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(length, dtype=float))
        return np.stack([self.shape_function(s, xi, l, order) for s in range(self.ns)])

    def shape_function(self, s: int, xi, l, order: int = 0) -> np.ndarray:
        """Scalar shape function s (or its ``order``-th x-derivative) of the quintic member."""
        a, k = divmod(s, self.nvec)
        table = _QUINTIC if self.columns[k] == 0 else _CUBIC
        coef = table[table.shape[0] // 2 * a + self.derivatives[k]]
        dcoef = np.polynomial.polynomial.polyder(coef, order) if order else coef
        return np.polynomial.polynomial.polyval(xi, dcoef) * l ** (self.derivatives[k] - order)


CUBIC = Family(3, NODAL_VECTORS, _COLUMN, (0, 1, 0, 0), "cubic", "ANCF3243 (Shabana-Yakoub)",
               shear_rules=(("gauss", 1), ("gauss", 2)), section_rule=("nodes", 2))
QUINTIC = Family(5, ("r", "r_x", "r_xx", "r_y", "r_yx", "r_z", "r_zx"), (0, 0, 0, 1, 1, 2, 2), (0, 1, 2, 0, 1, 0, 1),
                 "quintic", "ANCF quintic (r, r_x, r_xx, r_y, r_yx, r_z, r_zx)",
                 shear_rules=(("gauss", 3), ("gauss", 4)), section_rule=("lobatto", 4), structural=False)
CABLE = Family(3, ("r", "r_x"), (0, 0), (0, 1), "cable", "ANCF cable (Gerstmayr-Shabana 2006: r, r_x)")
FAMILIES = {3: CUBIC, 5: QUINTIC, "cable": CABLE}
ELEMENT_NAMES = {"cubic": 3, "quintic": 5, "cable": "cable"}


def family(order) -> Family:
    """The family member of ``order``: 3 or 'cubic' (the paper's element), 5 or 'quintic', 'cable' (r, r_x)."""
    if isinstance(order, Family):
        return order
    key = ELEMENT_NAMES.get(order, order) if isinstance(order, str) else order
    if isinstance(key, bool) or key not in FAMILIES:
        raise ValueError(f"element order must be 3 ('cubic') or 5 ('quintic'), or the element 'cable', got {order!r}")
    return FAMILIES[key]


class _MemberElement(_ShapeRows, Element):
    """A scikit-fem element of a family member on the reference line: its DOF layout (``nodal_dofs``, ``dofnames``,
    ``doflocs``: the nodal vectors' components at xi = 0 and 1) from the class's ``family``."""

    refdom = RefLine

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        fam = cls.family
        cls.nodal_dofs = fam.per_node
        cls.dofnames = [f"{v}^{c}" for v in fam.nodal_vectors for c in (1, 2, 3)]
        cls.doflocs = np.array([[0.0]] * fam.per_node + [[1.0]] * fam.per_node)


def _basis_point(fam: Family, mapping, X, i: int, tind):
    """Basis function i of a family member at the points X: (scalar function s, vector kind, component, xi, signed
    element length dx/dxi); scikit-fem's index error for an i outside the element."""
    if i < 0 or i >= fam.element_dofs:
        raise ValueError("Index larger than the number of basis functions.")  # scikit-fem's own message
    a, rem = divmod(i, fam.per_node)
    kind, comp = divmod(rem, 3)
    xi = X[0][None, :] if X.ndim == 2 else X[0]
    return fam.nvec * a + kind, kind, comp, xi, mapping.DF(X, tind)[0, 0]


class ElementBeam5(_MemberElement):
    """Higher-order member: quintic Hermite centre line (nodal r, r_x, r_xx), cubic Hermite section
    gradients (nodal r_y, r_yx, r_z, r_zx); 21 coordinates per node, value [r0 | r_y | r_z]."""

    family = QUINTIC
    maxdeg = 5

    def gbasis(self, mapping, X, i, tind=None):
        fam = self.family
        s, kind, comp, xi, length = _basis_point(fam, mapping, X, i, tind)
        xi, length = np.broadcast_arrays(xi, length)
        phi = [fam.shape_function(s, xi, length, k) for k in range(3)]
        return _matrix_field(phi, comp, fam.columns[kind])


ElementBeam3243.family = CUBIC


class ElementCable(_MemberElement):
    """Gradient-deficient ANCF cable (Gerstmayr & Shabana 2006): nodal r, r_x (6 coordinates per node), the cubic
    Hermite centre line of the paper's element without its section vectors. The value of a basis function is the
    position vector r0 (3,), ``grad`` its x-derivative (3, 1), ``hess`` the second (3, 1, 1); slopes stay physical
    gradients on any element length (the signed length from ``mapping.DF``, as for the other members)."""

    family = CABLE
    maxdeg = 3

    def gbasis(self, mapping, X, i, tind=None):
        s, kind, comp, xi, length = _basis_point(CABLE, mapping, X, i, tind)
        phi = [rows[s] for rows in self._shape_rows(CABLE, mapping, X, xi, length, tind)]
        value = np.zeros((3,) + phi[0].shape)
        grad = np.zeros((3, 1) + phi[0].shape)
        hess = np.zeros((3, 1, 1) + phi[0].shape)
        value[comp], grad[comp, 0], hess[comp, 0, 0] = phi
        return (DiscreteField(value=value, grad=grad, hess=hess),)


def element_for(order) -> Element:
    """A scikit-fem element instance of the family member ``order`` (3, 5, 'cable' or a Family)."""
    fam = family(order)
    return {"cubic": ElementBeam3243, "quintic": ElementBeam5, "cable": ElementCable}[fam.name]()
