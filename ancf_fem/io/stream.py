"""Streaming of a time history to disk: numbered .npz chunks written atomically plus an index JSON, so an
interrupted run keeps every completed chunk and can be resumed from its last saved state."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .atomic import atomic_write

FORMAT = "ancf-fem dynamics stream 1"
#: per-step arrays of a chunk (besides the restart data)
STEP_FIELDS = ("time", "q", "v", "kinetic", "strain", "gravity", "external_work", "dissipated", "total",
               "linear", "angular", "dt", "iterations", "failed_attempts", "residual_counts", "residuals")
ENERGY_FIELDS = ("kinetic", "strain", "gravity", "external_work", "dissipated", "total")


class RunStore:
    """A run directory: ``index.json`` (settings, chunk list) and ``chunk_000000.npz``, ... Each chunk holds its
    steps' arrays (STEP_FIELDS) and ``restart_*`` arrays: the integrator state after its last step."""

    def __init__(self, directory, meta: dict, resume: bool) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.index_path = self.dir / "index.json"
        self.meta = meta
        old = json.loads(self.index_path.read_text()) if self.index_path.exists() else None
        if resume and old is not None and old.get("chunks"):
            if old.get("format") != FORMAT:
                raise ValueError(f"{self.index_path} is not an {FORMAT!r} index (format {old.get('format')!r})")
            for key in ("n", "integrator", "rho_inf", "dt", "adaptive"):
                if old["meta"].get(key) != meta.get(key):
                    raise ValueError(f"cannot resume {self.dir}: it was run with {key} = {old['meta'].get(key)!r}, "
                                     f"now {meta.get(key)!r}")
            self.chunks = old["chunks"]
        else:
            for c in (old or {}).get("chunks", []):       # a fresh run replaces an old one
                (self.dir / c["file"]).unlink(missing_ok=True)
            self.chunks = []
            self._write_index()
        self._cache: dict[tuple[int, str], np.ndarray] = {}

    def _write_index(self) -> None:
        data = {"format": FORMAT, "meta": self.meta, "chunks": self.chunks}
        atomic_write(self.index_path, lambda fh: fh.write(json.dumps(data, indent=1).encode()))

    @property
    def steps_stored(self) -> int:
        return sum(c["records"] for c in self.chunks)

    def append(self, records: dict[str, np.ndarray], restart: dict[str, np.ndarray]) -> None:
        """Write one chunk (atomically), then list it in the index (atomically)."""
        k = int(records["time"].size)
        if k == 0:
            return
        name = f"chunk_{len(self.chunks):06d}.npz"
        arrays = dict(records)
        arrays.update({f"restart_{key}": np.asarray(val) for key, val in restart.items()})
        atomic_write(self.dir / name, lambda fh: np.savez(fh, **arrays))
        self.chunks.append({"file": name, "first": self.steps_stored, "records": k,
                            "t0": float(records["time"][0]), "t1": float(records["time"][-1])})
        self._write_index()

    def load(self, i: int, keys) -> dict[str, np.ndarray]:
        """Arrays ``keys`` of chunk i (only those are read from the file; the last ones read are kept)."""
        missing = [k for k in keys if (i, k) not in self._cache]
        if missing:
            if len(self._cache) > 8:
                self._cache.clear()
            with np.load(self.dir / self.chunks[i]["file"]) as f:
                for k in missing:
                    self._cache[(i, k)] = f[k]
        return {k: self._cache[(i, k)] for k in keys}

    def restart(self) -> dict[str, np.ndarray]:
        with np.load(self.dir / self.chunks[-1]["file"]) as f:
            return {k[len("restart_"):]: f[k] for k in f.files if k.startswith("restart_")}

    def small_fields(self) -> dict[str, np.ndarray]:
        """All per-step arrays except q and v, concatenated over the chunks."""
        keys = [k for k in STEP_FIELDS if k not in ("q", "v")]
        parts = [self.load(i, keys) for i in range(len(self.chunks))]
        return {k: np.concatenate([p[k] for p in parts]) if parts else np.zeros(0) for k in keys}


class ArrayReader:
    """Read-only, array-like view (steps, n) of ``q`` or ``v`` over the chunks of a RunStore, loaded on demand."""

    def __init__(self, store: RunStore, key: str, n: int) -> None:
        self.store, self.key, self.n = store, key, n
        self._starts = np.cumsum([0] + [c["records"] for c in store.chunks])

    @property
    def shape(self) -> tuple[int, int]:
        return int(self._starts[-1]), self.n

    def __len__(self) -> int:
        return int(self._starts[-1])

    def _row(self, i: int) -> np.ndarray:
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(f"step {i} out of range for {len(self)} stored steps")
        c = int(np.searchsorted(self._starts, i, side="right") - 1)
        return self.store.load(c, [self.key])[self.key][i - self._starts[c]]

    def __getitem__(self, item):
        if isinstance(item, (int, np.integer)):
            return self._row(int(item))
        if isinstance(item, tuple):
            rows, cols = item
            return self[rows][..., cols]
        rows = np.arange(len(self))[item]
        return np.array([self._row(int(i)) for i in rows]).reshape(-1, self.n)

    def columns(self, idx: np.ndarray) -> np.ndarray:
        """All steps of the coordinates ``idx``, chunk by chunk (never the whole history in memory)."""
        return np.concatenate([self._chunk(i)[:, idx] for i in range(len(self.store.chunks))])

    def _chunk(self, i: int) -> np.ndarray:
        return self.store.load(i, [self.key])[self.key]

    def __array__(self, dtype=None, copy=None):
        a = np.concatenate([self._chunk(i) for i in range(len(self.store.chunks))])
        return a.astype(dtype) if dtype is not None else a

    def __iter__(self):
        for i in range(len(self.store.chunks)):
            yield from self._chunk(i)
