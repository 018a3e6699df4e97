"""The switch of the compiled kernels (``cable_kernel``, ``structural_kernel``): numba when it imports and
``ANCF_NO_NUMBA`` is not set, else None and the numpy reference paths run (read once, at import)."""
from __future__ import annotations

import os

try:
    if os.environ.get("ANCF_NO_NUMBA"):
        raise ImportError("disabled by ANCF_NO_NUMBA")
    import numba
except ImportError:          # the numpy reference path runs instead
    numba = None

AVAILABLE = numba is not None
