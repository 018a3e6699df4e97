"""Progress of long runs: a tqdm bar with rate and time estimate, shown only on a terminal, and the
per-step lines of ``verbose`` printed above it.

The solvers' ``progress`` keyword: False (or None) shows nothing, True a bar on stderr, a text stream a
bar on that stream. A bar appears only if its stream is a terminal and the run takes longer than half a
second (short runs and logs stay clean)."""
from __future__ import annotations

import sys
from types import TracebackType
from typing import TextIO

from tqdm import tqdm

__all__ = ["Bar"]

#: seconds before a bar appears (a run that ends sooner shows none)
DELAY_S = 0.5
#: the bar's layout: counts as short floats (load factors, simulated seconds) rather than integers
_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} {unit} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


class Bar:
    """A progress bar over ``total`` (load factor 1, end time, number of steps or cases), or nothing.

    ``update_to(value, postfix)`` moves it, ``write(line, file)`` prints a verbose line (above the bar when
    there is one), ``close()`` removes it."""

    def __init__(self, progress: bool | TextIO | None, total: float, desc: str, unit: str = "") -> None:
        file = sys.stderr if progress is True else (progress or None)
        self._bar = None
        if file is not None:
            # disable=None: tqdm shows the bar only where the stream is a terminal
            self._bar = tqdm(total=total, desc=desc, unit=unit, file=file, disable=None, leave=False, delay=DELAY_S,
                             dynamic_ncols=True, bar_format=_FORMAT, mininterval=0.2)
            if self._bar.disable:
                self._bar = None
        self._n = 0.0

    @property
    def shown(self) -> bool:
        return self._bar is not None

    def update_to(self, value: float, postfix: str | None = None) -> None:
        if self._bar is None:
            return
        if postfix is not None:
            self._bar.set_postfix_str(postfix, refresh=False)
        self._bar.update(float(value) - self._n)
        self._n = float(value)

    def update(self, increment: float = 1.0, postfix: str | None = None) -> None:
        self.update_to(self._n + increment, postfix)

    def write(self, line: str, file: TextIO | None = None) -> None:
        """Print a line (without the bar being torn up by it)."""
        out = file if file is not None else sys.stdout
        if self._bar is not None:
            tqdm.write(line, file=out)
        else:
            print(line, file=out)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Bar:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
