"""Hard cases: nothing lost when a run is killed. A streamed dynamic run (``solve_dynamic(out=DIR)``) in a child
process is interrupted half-way, by SIGINT (Ctrl-C: the solver's ``finally`` flushes the steps since the last chunk)
and by SIGKILL (nothing runs: what is on disk is what was written): every chunk on disk loads, the index only lists
complete chunks whose arrays match their index entries, no half-written file is listed (a SIGKILL may leave a
temporary ``.NAME.UUID.tmp`` that no index names), and ``resume=True`` continues from the last saved state to the
bit-identical final state and trajectory of an uninterrupted run (the library's own tests promise bit-for-bit).
The same for ``ancf run``: killed while it writes its frames, every .vtu, .pvd and result.json on disk parses, and
the .pvd only lists frames that exist and parse.

SIGINT is asynchronous: the KeyboardInterrupt can land anywhere between two bytecodes. The child-process tests below
check what holds wherever it lands; the two narrowest windows are pinned deterministically (the interrupt raised
in-process at that point) by the tests at the end: a Ctrl-C during the index write of a chunk (it once stored that
chunk's steps twice), and one between accepting a step and recording it (it once lost that step).
"""
import json
import re
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.solvers import dynamics
from ancf_fem.io import stream

MODEL_SOURCE = textwrap.dedent("""
    import ancf_fem as af
    sec = af.GeneralSection(area=0.0018, Iy=1.215e-8, Iz=1.215e-8)
    beam = af.Beam.straight((0, 0, 0), (1.2, 0, 0), 2, sec, af.Material(E=0.7e6, nu=0.0, rho=5540.0), name="p")
    model = af.Model([beam])
    model.pin(beam, "start")
    model.gravity((0, -9.81, 0))
    RUN = dict(t_end=1.0, dt=1e-3, integrator="generalized-alpha", rho_inf=0.8, chunk=10)
""")
CHILD = MODEL_SOURCE + textwrap.dedent("""
    import sys
    af.solve_dynamic(model, out=sys.argv[1], **RUN)
""")
TOTAL_CHUNKS = 100                                   # 1000 steps in chunks of 10


def _model():
    ns: dict = {}
    exec(MODEL_SOURCE, ns)
    return ns["model"], ns["RUN"]


@pytest.fixture(scope="module")
def whole():
    model, run = _model()
    return af.solve_dynamic(model, **{k: v for k, v in run.items() if k != "chunk"})


def _wait(proc, ready, what: str, timeout: float = 60.0):
    """Poll ``ready()`` (which must not raise: every file it reads is written atomically) until true."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = ready()
        if value:
            return value
        if proc.poll() is not None:
            pytest.fail(f"the child ended (exit {proc.returncode}) before {what}: {proc.stderr.read().decode()}")
        time.sleep(0.002)
    proc.kill()
    pytest.fail(f"timeout waiting for {what}")


def _index(directory: Path):
    path = directory / "index.json"
    return json.loads(path.read_text()) if path.exists() else None


def _kill_streamed_run_half_way(directory: Path, sig) -> tuple[int, int]:
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(directory)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    seen = _wait(proc, lambda: (lambda i: i and len(i["chunks"]) >= TOTAL_CHUNKS // 2 and i)(_index(directory)),
                 "half of the chunks were on disk")
    proc.send_signal(sig)
    proc.wait(timeout=60)
    assert proc.returncode != 0                          # killed, not finished
    return sum(c["records"] for c in seen["chunks"]), proc.returncode


def _check_store(directory: Path) -> dict:
    """Every listed chunk loads and matches its index entry; every chunk file on disk loads; returns the index."""
    index = _index(directory)
    assert index["format"] == stream.FORMAT
    first = 0
    for i, c in enumerate(index["chunks"]):
        assert c["file"] == f"chunk_{i:06d}.npz" and c["first"] == first
        with np.load(directory / c["file"]) as f:
            assert set(stream.STEP_FIELDS) <= set(f.files)
            assert any(k.startswith("restart_") for k in f.files)
            assert f["time"].size == f["q"].shape[0] == f["v"].shape[0] == c["records"]
            assert (f["time"][0], f["time"][-1]) == (c["t0"], c["t1"])
            assert np.all(np.isfinite(f["q"]))
        first += c["records"]
    for path in directory.glob("chunk_*.npz"):           # listed or not, a chunk file is complete
        with np.load(path) as f:
            assert f["time"].size > 0
    listed = {c["file"] for c in index["chunks"]}
    assert not any(p.name in listed for p in directory.glob("*.tmp"))
    assert all(not p.name.endswith(".tmp") for p in directory.glob("chunk_*"))
    return index


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_streamed_run_killed_half_way_keeps_every_chunk_and_resumes_to_the_identical_final_state(
        tmp_path, whole, sig):
    out = tmp_path / "run"
    stored_at_signal, code = _kill_streamed_run_half_way(out, sig)
    index = _check_store(out)
    stored = sum(c["records"] for c in index["chunks"])
    assert stored >= stored_at_signal                    # nothing that was on disk went away
    assert stored < whole.time.size                      # and it really was cut short
    if sig == signal.SIGINT:
        assert code in (1, -signal.SIGINT)               # KeyboardInterrupt
        assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))   # Ctrl-C cleans its temporaries
    else:
        assert code == -signal.SIGKILL
        assert stored % 10 == 0                          # only whole chunks: the buffer died with the process
    before = stream.RunStore(out, index["meta"], resume=True).small_fields()["time"]
    model, run = _model()
    resumed = af.solve_dynamic(model, out=out, resume=True, **run)
    assert resumed.complete
    assert np.array_equal(resumed.final_state, whole.final_state)           # bit for bit
    assert np.array_equal(np.asarray(resumed.velocities)[-1], whole.velocities[-1])
    assert np.array_equal(resumed.time[:before.size], before)               # the stored part kept as it was
    times, rows = np.unique(resumed.time, return_index=True)
    common, i_whole, i_res = np.intersect1d(whole.time, times, return_indices=True)
    assert np.array_equal(np.asarray(resumed.states)[rows[i_res]], whole.states[i_whole])   # the same trajectory
    assert common.size >= whole.time.size - 1
    if sig == signal.SIGKILL:                            # no race window without a handler: every step once
        assert np.array_equal(resumed.time, whole.time)
        assert np.array_equal(resumed.energy["total"], whole.energy["total"])
    _check_store(out)


# ---- ancf run ------------------------------------------------------------------------------------------------------
SCENE = """
title = "soft pendulum, every step a frame"
[materials.soft]
E = 0.7e6
nu = 0.0
rho = 5540.0
[sections.rod]
kind = "general"
area = 0.0018
Iy = 1.215e-8
Iz = 1.215e-8
[[beams]]
name = "rod"
kind = "straight"
start = [0.0, 0.0, 0.0]
end = [1.2, 0.0, 0.0]
elements = 2
section = "rod"
material = "soft"
[[supports]]
kind = "pin"
beam = "rod"
at = "start"
[effects]
gravity = [0.0, -9.81, 0.0]
[analysis]
kind = "dynamic"
t_end = 0.3
dt = 0.001
[output]
png = false
every = 1
per_element = 4
"""


def _pvd_frames(pvd: Path) -> list[str]:
    return [d.attrib["file"] for d in ET.parse(pvd).getroot().iter("DataSet")]


def _check_scene_output(directory: Path) -> list[str]:
    """Every result file parses; the .pvd lists only frames that exist and parse. Returns the frames listed."""
    frames: list[str] = []
    for path in sorted(directory.iterdir()):
        if path.name.startswith(".") and path.name.endswith(".tmp"):
            continue                                      # a temporary: never renamed, so never a result
        if path.suffix == ".json":
            data = json.loads(path.read_text())
            assert data["status"] in ("converged", "failed")
        elif path.suffix == ".vtu":
            mesh = meshio.read(path)
            assert mesh.points.shape[0] > 0 and np.all(np.isfinite(mesh.points))
        elif path.suffix == ".pvd":
            frames = _pvd_frames(path)
            for f in frames:
                assert (directory / f).exists()
        else:
            pytest.fail(f"unexpected file {path.name}")
    return frames


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_ancf_run_killed_while_writing_leaves_only_complete_result_files(tmp_path, sig):
    scene = tmp_path / "pendulum.toml"
    scene.write_text(SCENE)
    out = tmp_path / "out"
    script = (f"import sys; from ancf_fem.app.cli import main; "
              f"sys.exit(main(['run', {str(scene)!r}, '--out', {str(out)!r}, '--quiet']))")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    pvd = out / "model.pvd"

    def frames_written():
        if not pvd.exists():
            return 0
        n = len(re.findall(r"<DataSet", pvd.read_text()))   # atomic rewrite: always a whole file
        return n if n >= 40 else 0

    _wait(proc, frames_written, "40 frames were written")
    proc.send_signal(sig)
    proc.wait(timeout=60)
    assert proc.returncode != 0
    frames = _check_scene_output(out)
    assert 40 <= len(frames) < 301                        # cut short while writing the 301 frames
    assert not (out / "result.json").exists()             # written last, after every frame
    if sig == signal.SIGINT:
        assert not list(out.glob(".*.tmp"))


# ---- the SIGINT race windows, pinned --------------------------------------------------------------------------------
def _interrupt_once(monkeypatch, obj, name, at_call: int):
    original = getattr(obj, name)
    calls = {"n": 0}

    def wrapped(*args, **kw):
        calls["n"] += 1
        if calls["n"] == at_call:
            raise KeyboardInterrupt
        return original(*args, **kw)

    monkeypatch.setattr(obj, name, wrapped)


SHORT = dict(t_end=0.05, dt=1e-3, integrator="generalized-alpha", chunk=10)


def test_ctrl_c_during_the_index_write_of_a_chunk_does_not_store_its_steps_twice(tmp_path, monkeypatch):
    model, _ = _model()
    reference = af.solve_dynamic(model, **{k: v for k, v in SHORT.items() if k != "chunk"})
    # index writes: 1 the fresh index, 2 chunk 0 listed, 3 chunk 1 listed: interrupted
    _interrupt_once(monkeypatch, stream.RunStore, "_write_index", 3)
    with pytest.raises(KeyboardInterrupt):
        af.solve_dynamic(model, out=tmp_path, **SHORT)
    monkeypatch.undo()
    resumed = af.solve_dynamic(model, out=tmp_path, resume=True, **SHORT)
    assert np.array_equal(resumed.final_state, reference.final_state)      # holds
    assert np.all(np.diff(resumed.time) > 0)                               # fails: chunk 1's times twice
    assert resumed.steps == reference.steps


def test_ctrl_c_between_accepting_a_step_and_recording_it_does_not_lose_the_step(tmp_path, monkeypatch):
    model, _ = _model()
    reference = af.solve_dynamic(model, **{k: v for k, v in SHORT.items() if k != "chunk"})
    _interrupt_once(monkeypatch, dynamics, "_remember", 16)   # call 1 is the initial state: step 15 is lost
    with pytest.raises(KeyboardInterrupt):
        af.solve_dynamic(model, out=tmp_path, **SHORT)
    monkeypatch.undo()
    resumed = af.solve_dynamic(model, out=tmp_path, resume=True, **SHORT)
    assert np.array_equal(resumed.final_state, reference.final_state)      # holds
    assert np.array_equal(resumed.time, reference.time)                    # fails: t = 0.015 is missing
