"""Files written whole or not at all: a temporary file in the same directory, flushed, then renamed."""
from __future__ import annotations

import contextlib
import os
import uuid
from pathlib import Path
from typing import Callable, Iterator


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success move it over ``path``, on failure delete it.

    The temporary file lives in the same directory so that os.replace is an atomic rename; a uuid
    name (rather than mkstemp) keeps the usual umask-based permissions of the final file."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}{suffix}")
    try:
        yield tmp
        # flush to disk before the rename so that a crash cannot leave a renamed but empty file
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def atomic_write(path: str | os.PathLike[str], write: Callable) -> Path:
    """Call ``write(binary file handle)`` on a temporary file and rename it over ``path``."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            write(fh)
    return Path(path)
