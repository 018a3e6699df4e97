"""ancf-fem: large-rotation, large-deformation 3D beams with the absolute nodal coordinate formulation
(Shabana & Yakoub 2000) as scikit-fem elements and forms."""
from .element import ElementBeam3243, NODAL_VECTORS, vector_index
from .geometry import Beam
from .material import Material
from .modal import Buckling, Modes, solve_buckling, solve_modes
from .model import Model
from .section import Circle, GeneralSection, Rectangle
from .static import SolverError, StaticResult, solve_arclength, solve_linear, solve_static

__all__ = ["Beam", "Circle", "ElementBeam3243", "GeneralSection", "Material", "Model", "NODAL_VECTORS",
           "Rectangle", "SolverError", "StaticResult", "solve_arclength", "solve_linear", "solve_static", "vector_index"]
__version__ = "0.1.0"
