"""The library's exceptions, in one place (every other module imports them from here; the old import paths,
``ancf_fem.solvers.static.SolverError`` and ``ancf_fem.app.scene.SceneError``, re-export them).

- ``SolverError``: a solver that did not converge or blew up; carries the ``history`` of what it did and the
  last good ``state``. Never a silently wrong result.
- ``SceneError``: a scene that cannot be run (a ValueError; the message names the key path and value).
- ``AnalysisUnavailable``: the scene asks for an analysis this installation does not provide.
- ``StudyError``: a study that cannot be set up (a ValueError).
- ``PeerUnavailable``: a peer code (Exudyn) is not installed or refused a case."""
from __future__ import annotations

import numpy as np


class SolverError(RuntimeError):
    """A solver did not converge; ``history`` holds what it did (load steps, iterations, residuals)."""

    def __init__(self, message: str, history: list | None = None, state: np.ndarray | None = None):
        super().__init__(message)
        self.history = history or []
        self.state = state


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key path and the offending value."""


class AnalysisUnavailable(RuntimeError):
    """The scene asks for an analysis that this installation of ancf_fem does not provide."""


class StudyError(ValueError):
    """A study that cannot be set up; the message names the offending text or setting."""


class PeerUnavailable(RuntimeError):
    """The peer cannot run this case (not installed, or the case needs what the peer's element lacks)."""
