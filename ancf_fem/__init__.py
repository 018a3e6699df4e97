"""ancf-fem: large-rotation, large-deformation 3D beams with the absolute nodal coordinate formulation
(Shabana & Yakoub 2000) as scikit-fem elements and forms."""
from .element import ElementBeam3243, ElementBeam5, NODAL_VECTORS, family as element_family, vector_index
from .geometry import Beam
from .material import Material
from .modal import Buckling, Modes, solve_buckling, solve_modes
from .model import Model
from .section import Circle, GeneralSection, Rectangle
from .damping import KelvinVoigt, Rayleigh
from .dynamics import DynamicResult, StepControl, critical_time_step, rigid_state, solve_dynamic
from .joints import DrivenNode, Revolute, Spherical
from .errors import SolverError
from .scene import Scene, SceneError
from .newton import NewtonResult, NewtonSettings
from .static import LoadStepping, StaticResult, solve_arclength, solve_linear, solve_static

__all__ = ["Beam", "Circle", "ElementBeam3243", "ElementBeam5", "element_family", "GeneralSection", "Material", "Model", "NODAL_VECTORS",
           "Rectangle", "SolverError", "StaticResult", "solve_arclength", "solve_linear", "solve_static", "vector_index"]
__all__ += ["DrivenNode", "DynamicResult", "KelvinVoigt", "Rayleigh", "Revolute", "Spherical",
            "critical_time_step", "rigid_state", "solve_dynamic"]
__all__ += ["Buckling", "Modes", "solve_buckling", "solve_modes"]
__all__ += ["LoadStepping", "NewtonResult", "NewtonSettings", "StepControl"]
from .polynomial import beam_coefficients, coefficients_from_nodal, evaluate_polynomial, nodal_from_coefficients  # noqa: E402
from .cholesky import CholeskyCoordinates, CholeskyRun, solve_explicit_p  # noqa: E402

__all__ += ["beam_coefficients", "coefficients_from_nodal", "evaluate_polynomial", "nodal_from_coefficients",
            "CholeskyCoordinates", "CholeskyRun", "solve_explicit_p"]
__version__ = "0.1.0"
__all__ += ["Scene", "SceneError"]
from forms.structural import StructuralStiffness, StructuralTerms  # noqa: E402  (switches of the structural energy)

__all__ += ["StructuralStiffness", "StructuralTerms"]
