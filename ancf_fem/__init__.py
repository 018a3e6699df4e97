"""ancf-fem: large-rotation, large-deformation 3D beams with the absolute nodal coordinate formulation
(Shabana & Yakoub 2000) as scikit-fem elements and forms."""
from .fe.element import ElementBeam3243, ElementBeam5, NODAL_VECTORS, family as element_family, vector_index
from .fe.geometry import Beam
from .fe.material import Material
from .solvers.modal import Buckling, Modes, solve_buckling, solve_modes
from .model import Model
from .fe.section import Circle, GeneralSection, Rectangle
from .energy.damping import KelvinVoigt, Rayleigh
from .solvers.dynamics import DynamicResult, StepControl, critical_time_step, rigid_state, solve_dynamic
from .solvers.joints import DrivenNode, Revolute, Spherical
from .errors import SolverError
from .app.scene import Scene, SceneError
from .solvers.newton import NewtonResult, NewtonSettings
from .solvers.critical import CriticalSettings
from .solvers.static import LoadStepping, StaticResult, solve_arclength, solve_linear, solve_static

__all__ = ["Beam", "Circle", "ElementBeam3243", "ElementBeam5", "element_family", "GeneralSection", "Material", "Model", "NODAL_VECTORS",
           "Rectangle", "SolverError", "StaticResult", "solve_arclength", "solve_linear", "solve_static", "vector_index"]
__all__ += ["DrivenNode", "DynamicResult", "KelvinVoigt", "Rayleigh", "Revolute", "Spherical",
            "critical_time_step", "rigid_state", "solve_dynamic"]
__all__ += ["Buckling", "Modes", "solve_buckling", "solve_modes"]
__all__ += ["CriticalSettings", "LoadStepping", "NewtonResult", "NewtonSettings", "StepControl"]
from .post.polynomial import beam_coefficients, coefficients_from_nodal, evaluate_polynomial, nodal_from_coefficients  # noqa: E402
from .solvers.cholesky import CholeskyCoordinates, CholeskyRun, solve_explicit_p  # noqa: E402

__all__ += ["beam_coefficients", "coefficients_from_nodal", "evaluate_polynomial", "nodal_from_coefficients",
            "CholeskyCoordinates", "CholeskyRun", "solve_explicit_p"]
from .version import __version__  # noqa: E402
__all__ += ["Scene", "SceneError"]
from forms.structural import StructuralStiffness, StructuralTerms  # noqa: E402  (switches of the structural energy)

__all__ += ["StructuralStiffness", "StructuralTerms"]
