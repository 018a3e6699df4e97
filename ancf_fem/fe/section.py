"""Beam cross-sections: area moments, torsion and shear constants, section quadrature rules and outlines."""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np
from scipy.special import zeta

from ..validate import finite_positive
from .quadrature import gauss_legendre

__all__ = ["Section", "Rectangle", "Circle", "GeneralSection"]

Rule = tuple[np.ndarray, np.ndarray, np.ndarray]

# Sum over odd n of 1/n^5; lets the St. Venant series be summed as a fast-decaying correction.
_ODD_ZETA5 = (31.0 / 32.0) * float(zeta(5.0))


class Section(Protocol):
    """What the beam elements need from a cross-section (coordinates y, z about the centroid)."""

    @property
    def area(self) -> float: ...
    @property
    def Iy(self) -> float: ...
    @property
    def Iz(self) -> float: ...
    @property
    def Iyz(self) -> float: ...
    @property
    def Ip(self) -> float: ...
    @property
    def torsion_constant(self) -> float: ...
    def moment(self, m: int, n: int) -> float: ...
    def shear_factor(self, nu: float) -> float: ...
    def rule(self, degree: int = 4) -> Rule: ...
    def outline(self, n: int = 32) -> np.ndarray: ...


def _exponents(m: int, n: int) -> tuple[int, int]:
    m, n = operator.index(m), operator.index(n)
    if m < 0 or n < 0:
        raise ValueError(f"moment exponents must be >= 0, got m={m}, n={n}")
    return m, n


def _degree(degree: int) -> int:
    d = operator.index(degree)
    if d < 0:
        raise ValueError(f"degree must be >= 0, got {degree!r}")
    return d


def _check_nu(nu: float) -> float:
    nu = float(nu)
    if not (math.isfinite(nu) and -1.0 < nu <= 0.5):
        raise ValueError(f"nu must be in (-1, 0.5], got {nu!r}")
    return nu


def _line_moment(length: float, m: int) -> float:
    """Exact integral of t^m over [-length/2, length/2]."""
    if m % 2:
        return 0.0
    return 2.0 * (0.5 * length) ** (m + 1) / (m + 1)


def _rect_rule(width: float, height: float, degree: int) -> Rule:
    # Tensor Gauss-Legendre: k points integrate degree 2k-1 per direction, and y^m z^n with
    # m + n <= degree needs each direction exact to `degree`.
    k = (degree + 2) // 2  # == ceil((degree + 1) / 2)
    x, w = gauss_legendre(k)                       # on [0, 1]: centred at x = 1/2
    y, z = np.meshgrid(width * (x - 0.5), height * (x - 0.5), indexing="ij")
    wyz = np.outer(width * height * w, w)
    return y.ravel(), z.ravel(), wyz.ravel()


def _rect_outline(width: float, height: float, n: int) -> np.ndarray:
    """Counter-clockwise boundary from corner (-b/2, -h/2); extra points spread over edges by length."""
    corners = 0.5 * np.array([[-width, -height], [width, -height], [width, height], [-width, height]])
    lengths = np.array([width, height, width, height])
    extra = max(operator.index(n), 4) - 4
    # Largest-remainder split so the counts add up exactly to `extra`.
    share = extra * lengths / lengths.sum()
    counts = np.floor(share).astype(int)
    counts[np.argsort(counts - share)[: extra - counts.sum()]] += 1
    pieces = []
    for i in range(4):
        t = np.arange(counts[i] + 1)[:, None] / (counts[i] + 1)
        pieces.append(corners[i] + t * (corners[(i + 1) % 4] - corners[i]))
    return np.vstack(pieces)


def rect_torsion(width: float, height: float) -> float:
    """St. Venant torsion constant of a solid rectangle."""
    b, h = max(width, height), min(width, height)
    # sum tanh(x_n)/n^5 = sum 1/n^5 - sum (1 - tanh x_n)/n^5; the correction decays like
    # exp(-n*pi*b/h) with b >= h, so 40 odd terms are far below 1e-16.
    n = np.arange(1, 80, 2, dtype=float)
    e = np.exp(-n * np.pi * b / h)  # = exp(-2 x_n), x_n = n pi b / (2h); never overflows
    series = _ODD_ZETA5 - np.sum(2.0 * e / (1.0 + e) / n**5)
    return b * h**3 / 3.0 * (1.0 - 192.0 / np.pi**5 * (h / b) * series)


class _Symmetric:
    """Sections symmetric about both axes: no product moment; the polar moment is Iy + Iz."""

    @property
    def Iyz(self) -> float:
        return 0.0

    @property
    def Ip(self) -> float:
        return self.Iy + self.Iz


@dataclass(frozen=True)
class Rectangle(_Symmetric):
    """Solid rectangle, width along y and height along z, centred on the centroid."""

    width: float
    height: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "width", finite_positive("width", self.width))
        object.__setattr__(self, "height", finite_positive("height", self.height))

    @property
    def area(self) -> float:
        return self.width * self.height

    @property
    def Iy(self) -> float:
        return self.width * self.height**3 / 12.0

    @property
    def Iz(self) -> float:
        return self.height * self.width**3 / 12.0

    @property
    def torsion_constant(self) -> float:
        return rect_torsion(self.width, self.height)

    def moment(self, m: int, n: int) -> float:
        """Exact integral of y^m z^n over the section."""
        m, n = _exponents(m, n)
        return _line_moment(self.width, m) * _line_moment(self.height, n)

    def shear_factor(self, nu: float) -> float:
        """Cowper (1966) Timoshenko shear coefficient 10(1+nu)/(12+11nu)."""
        nu = _check_nu(nu)
        return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)

    def rule(self, degree: int = 4) -> Rule:
        """Gauss-Legendre tensor rule (y, z, w) exact for y^m z^n, m + n <= degree."""
        return _rect_rule(self.width, self.height, _degree(degree))

    def outline(self, n: int = 32) -> np.ndarray:
        """(max(n, 4), 2) counter-clockwise boundary points: the corners plus points along the edges."""
        return _rect_outline(self.width, self.height, n)


@dataclass(frozen=True)
class Circle(_Symmetric):
    """Solid circle of the given diameter, centred on the origin."""

    diameter: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "diameter", finite_positive("diameter", self.diameter))

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter

    @property
    def area(self) -> float:
        return np.pi * self.radius**2

    @property
    def Iy(self) -> float:
        return np.pi * self.diameter**4 / 64.0

    @property
    def Iz(self) -> float:
        return self.Iy

    @property
    def torsion_constant(self) -> float:
        # A circle does not warp, so J equals the polar moment.
        return np.pi * self.diameter**4 / 32.0

    def moment(self, m: int, n: int) -> float:
        """Exact integral of y^m z^n: R^(m+n+2)/(m+n+2) * 2 B((m+1)/2, (n+1)/2) for even m, n."""
        m, n = _exponents(m, n)
        if m % 2 or n % 2:
            return 0.0
        a, b = 0.5 * (m + 1), 0.5 * (n + 1)
        beta = math.exp(math.lgamma(a) + math.lgamma(b) - math.lgamma(a + b))
        k = m + n + 2
        return 2.0 * beta * self.radius**k / k

    def shear_factor(self, nu: float) -> float:
        """Cowper (1966) Timoshenko shear coefficient 6(1+nu)/(7+6nu)."""
        nu = _check_nu(nu)
        return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)

    def rule(self, degree: int = 4) -> Rule:
        """Polar rule (y, z, w) exact for y^m z^n, m + n <= degree.

        y^m z^n r dr dtheta = r^(k+1) cos^m sin^n, k = m + n. The equal-angle trapezoid rule with
        N points is exact for trigonometric polynomials of degree < N, so N = 2*(degree//2 + 1)
        (even, hence symmetric about both axes) covers degree. Gauss-Legendre with
        degree//2 + 1 points in r is exact for r^(k+1) when k is even; odd k have odd m or n,
        whose angular sum is exactly zero, so the radial error there is multiplied by zero.
        """
        d = _degree(degree)
        nr = d // 2 + 1
        nt = 2 * nr
        R = self.radius
        x, w = gauss_legendre(nr)
        r = R * x
        wr = R * w * r  # Jacobian r folded into the radial weight
        theta = 2.0 * np.pi * np.arange(nt) / nt
        y = np.outer(r, np.cos(theta)).ravel()
        z = np.outer(r, np.sin(theta)).ravel()
        wyz = np.outer(wr, np.full(nt, 2.0 * np.pi / nt)).ravel()
        return y, z, wyz

    def outline(self, n: int = 32) -> np.ndarray:
        """(n, 2) counter-clockwise boundary points at equal angles, starting on the +y axis."""
        n = operator.index(n)
        if n < 3:
            raise ValueError(f"n must be >= 3 for a circle outline, got {n}")
        theta = 2.0 * np.pi * np.arange(n) / n
        return self.radius * np.column_stack([np.cos(theta), np.sin(theta)])


@dataclass(frozen=True, init=False, repr=False)
class GeneralSection:
    """Section given only by its area moments.

    Quadrature, outline and moments of order > 2 come from the equivalent rectangle: width
    sqrt(12 Iu/A), height sqrt(12 Iv/A) along the principal axes (u, v) (rotated when Iyz != 0),
    carrying the area A spread uniformly over it. Its size b*h equals A only for sections that
    really are rectangles; otherwise the density A/(b h) != 1 is what makes area and second
    moments match. Orders 0..2 reproduce the given values; higher orders are a modelling choice.
    """

    area: float
    Iy: float
    Iz: float
    Iyz: float
    J: float
    name: str
    _shear: float | Callable[[float], float] = field(compare=False)

    def __init__(
        self,
        area: float,
        Iy: float,
        Iz: float,
        Iyz: float = 0.0,
        J: float | None = None,
        shear_factor: float | Callable[[float], float] | None = None,
        name: str = "general",
    ) -> None:
        area, Iy, Iz = finite_positive("area", area), finite_positive("Iy", Iy), finite_positive("Iz", Iz)
        try:
            Iyz = float(Iyz)
        except (TypeError, ValueError):
            Iyz = math.nan
        if not math.isfinite(Iyz) or Iy * Iz <= Iyz**2:
            raise ValueError(f"Iyz must be finite with Iy*Iz > Iyz**2, got {Iyz!r} (Iy={Iy!r}, Iz={Iz!r})")
        J = Iy + Iz if J is None else finite_positive("J", J)
        if shear_factor is None:
            shear = 5.0 / 6.0
        elif callable(shear_factor):
            shear = shear_factor
        else:
            shear = finite_positive("shear_factor", shear_factor)
        for key, value in dict(area=area, Iy=Iy, Iz=Iz, Iyz=Iyz, J=J, name=str(name), _shear=shear).items():
            object.__setattr__(self, key, value)

    def __repr__(self) -> str:
        shear = getattr(self._shear, "__name__", "callable") if callable(self._shear) else f"{self._shear:.6g}"
        return (
            f"GeneralSection(name={self.name!r}, area={self.area:.6g}, Iy={self.Iy:.6g}, Iz={self.Iz:.6g}, "
            f"Iyz={self.Iyz:.6g}, J={self.J:.6g}, shear_factor={shear})"
        )

    @property
    def Ip(self) -> float:
        return self.Iy + self.Iz

    @property
    def torsion_constant(self) -> float:
        return self.J

    @property
    def principal_angle(self) -> float:
        """Angle from +y to the equivalent rectangle's width axis, in [-pi/4, pi/4]."""
        if self.Iyz == 0.0:
            return 0.0
        if self.Iz == self.Iy:
            return math.copysign(0.25 * math.pi, self.Iyz)
        # Smallest rotation that makes the product moment vanish: tan 2t = 2 Iyz / (Iz - Iy).
        return 0.5 * math.atan(2.0 * self.Iyz / (self.Iz - self.Iy))

    @property
    def equivalent_rectangle(self) -> Rectangle:
        """Rectangle in principal axes with the section's radii of gyration (its area may differ from A)."""
        t = self.principal_angle
        c, s = math.cos(t), math.sin(t)
        Iu = self.Iz * c * c + 2.0 * self.Iyz * c * s + self.Iy * s * s  # integral of u^2
        Iv = self.Iz * s * s - 2.0 * self.Iyz * c * s + self.Iy * c * c  # integral of v^2
        return Rectangle(math.sqrt(12.0 * Iu / self.area), math.sqrt(12.0 * Iv / self.area))

    def moment(self, m: int, n: int) -> float:
        """Exact integral of y^m z^n over the (rotated) equivalent rectangle."""
        m, n = _exponents(m, n)
        if m + n == 0:
            return self.area
        if m + n == 2:  # return the given values, not their round trip through the rectangle
            return {(2, 0): self.Iz, (1, 1): self.Iyz, (0, 2): self.Iy}[(m, n)]
        rect = self.equivalent_rectangle
        scale = self.area / rect.area  # uniform density that makes the total weight A
        t = self.principal_angle
        c, s = math.cos(t), math.sin(t)
        # y = c u - s v, z = s u + c v; expand binomially and integrate u^p v^q on the rectangle.
        total = 0.0
        for i in range(m + 1):
            for j in range(n + 1):
                p, q = (m - i) + (n - j), i + j
                if p % 2 or q % 2:
                    continue
                coef = math.comb(m, i) * math.comb(n, j) * c ** (m - i) * (-s) ** i * s ** (n - j) * c**j
                total += coef * rect.moment(p, q)
        return scale * total

    @property
    def shear_is_constant(self) -> bool:
        """Whether the shear coefficient is a constant rather than a function of nu (a scene can state it)."""
        return not callable(self._shear)

    def shear_factor(self, nu: float) -> float:
        """The given shear coefficient (a constant or a function of nu); 5/6 by default."""
        nu = _check_nu(nu)
        return float(self._shear(nu)) if callable(self._shear) else self._shear

    def _rotate(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = self.principal_angle
        c, s = math.cos(t), math.sin(t)
        return c * u - s * v, s * u + c * v

    def rule(self, degree: int = 4) -> Rule:
        """Equivalent-rectangle Gauss rule (y, z, w), exact for y^m z^n, m + n <= degree."""
        rect = self.equivalent_rectangle
        u, v, w = rect.rule(degree)
        y, z = self._rotate(u, v)  # rotation keeps total degree, so exactness carries over
        return y, z, w * (self.area / rect.area)

    def outline(self, n: int = 32) -> np.ndarray:
        """Counter-clockwise boundary of the equivalent rectangle (encloses b*h, not necessarily A)."""
        uv = self.equivalent_rectangle.outline(n)
        return np.column_stack(self._rotate(uv[:, 0], uv[:, 1]))
