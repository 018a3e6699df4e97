"""Every .vtu and .pvd that the demo and the example scenes write opens in ParaView's own readers (pvpython):
the point arrays and point counts are those written, the series have one time step per frame (a static
load path: the load factors), and ParaView renders the demo's load path headless (under xvfb-run).

Needs Debian's ParaView (``apt-get install python3-paraview xvfb``, as .ci/run does); skips without it."""
import json
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

from ancf_fem.app.demo import demo_scene
from ancf_fem.app.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenes"
PVPYTHON = shutil.which("pvpython")
XVFB = shutil.which("xvfb-run")

pytestmark = pytest.mark.skipif(PVPYTHON is None, reason="ParaView's pvpython is not installed (Debian: "
                                "apt-get install python3-paraview xvfb); the ParaView reader test cannot run")

#: the ParaView side: read every file with ParaView's readers, report arrays, points and time steps as JSON,
#: and (with an image path) render the last frame of one series coloured by a field
SCRIPT = r"""
import json, sys
from paraview.simple import (ColorBy, GetActiveViewOrCreate, PVDReader, ResetCamera, SaveScreenshot, Show,
                             XMLUnstructuredGridReader)
files, image, series, field = json.loads(open(sys.argv[1]).read())
out = {}
for f in files:
    r = PVDReader(FileName=f) if f.endswith(".pvd") else XMLUnstructuredGridReader(FileName=[f])
    times = [float(t) for t in r.TimestepValues] if f.endswith(".pvd") else []
    r.UpdatePipeline(times[-1] if times else 0.0)
    info = r.GetDataInformation()
    out[f] = {"arrays": sorted(r.PointData.keys()), "points": int(info.GetNumberOfPoints()), "times": times}
if image:
    r = PVDReader(FileName=series)
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [640, 400]
    view.ViewTime = r.TimestepValues[-1]
    display = Show(r, view)
    ColorBy(display, ("POINTS", field, "Magnitude"))
    display.RescaleTransferFunctionToDataRange(True, False)
    display.SetScalarBarVisibility(view, True)
    view.CameraPosition, view.CameraFocalPoint, view.CameraViewUp = [0.5, -3.0, 0.0], [0.5, 0.0, 0.0], [0, 0, 1]
    ResetCamera(view)
    SaveScreenshot(image, view, ImageResolution=[640, 400])
print("PARAVIEW-JSON " + json.dumps(out))
"""


def _small(d: dict, steps: bool = True) -> dict:
    """A scene at test size: 4 elements per beam sampled twice each, few steps, no PNG (pictures are tested
    elsewhere)."""
    for b in d["beams"]:
        b["elements"] = min(int(b["elements"]), 4)
    d.setdefault("output", {}).update(png=False, per_element=2)
    a = d["analysis"] if steps else {"kind": None}
    if a["kind"] == "static":
        a["load_steps"] = 3
    elif a["kind"] == "arclength":
        a["max_steps"] = 5
    elif a["kind"] in ("modal", "buckling"):
        a["k"] = 1
    elif a["kind"] == "dynamic":
        a["t_end"] = 4 * float(a["dt"])
        d["output"]["every"] = 1
    return d


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Run the demo (4 elements) and every example scene (reduced), then ParaView on all their files."""
    root = tmp_path_factory.mktemp("paraview")
    demo = Scene.from_dict(_small(demo_scene().to_dict(), steps=False))
    runs = {"demo": demo.run(out=root / "demo", quiet=True)}
    for path in sorted(EXAMPLES.glob("*.toml")):
        scene = Scene.from_dict(_small(Scene.from_toml(path).to_dict()))
        runs[path.stem] = scene.run(out=root / path.stem, quiet=True)
    files = sorted(str(p) for p in root.rglob("*") if p.suffix in (".vtu", ".pvd"))
    render = XVFB is not None
    image = root / "paraview.png"
    series = str(runs["demo"].files["path"])
    (root / "job.json").write_text(json.dumps([files, str(image) if render else "", series, "displacement"]))
    (root / "read.py").write_text(SCRIPT)
    # pvpython needs X to render (--force-offscreen-rendering segfaults in this build): a virtual one
    # -a searches upward from -n for a free display; a per-process start keeps concurrent test runs on one
    # machine from racing for the same display number (xvfb-run's default :99)
    job = [PVPYTHON, str(root / "read.py"), str(root / "job.json")]
    for attempt in range(2):
        cmd = ([XVFB, "-a", "-n", str(100 + (os.getpid() + 401 * attempt) % 800)] if render else []) + job
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
        # a virtual X server that lost its connection on a loaded machine is the environment, not the files:
        # one more try on another display; a second failure reports both streams below
        if proc.returncode == 0 or "bad X server connection" not in proc.stdout + proc.stderr:
            break
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("PARAVIEW-JSON ")]
    assert proc.returncode == 0 and lines, f"pvpython failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return runs, json.loads(lines[-1][len("PARAVIEW-JSON "):]), image if render else None


def test_paraview_reads_every_file_with_the_arrays_and_points_written(written):
    runs, seen, _ = written
    vtu = [f for f in seen if f.endswith(".vtu")]
    assert len(vtu) >= 6 * 2 and len(seen) > len(vtu)        # every run's tubes (or frames) and its series
    for f in vtu:
        mesh = meshio.read(f)
        assert seen[f]["points"] == len(mesh.points) > 0, f
        assert seen[f]["arrays"] == sorted(mesh.point_data), f
        assert {"s", "displacement", "beam_id", "section_triad", "curvature"} <= set(seen[f]["arrays"]), f


def test_every_series_has_one_paraview_time_step_per_frame(written):
    _, seen, _ = written
    for f in (f for f in seen if f.endswith(".pvd")):
        frames = ET.parse(f).getroot().findall("./Collection/DataSet")
        assert len(seen[f]["times"]) == len(frames) > 0, f
        assert seen[f]["times"] == sorted(float(ds.get("timestep")) for ds in frames), f


def test_static_load_paths_are_series_over_the_load_factor(written):
    runs, seen, _ = written
    for name in ("demo", "frame_static"):
        run = runs[name]
        pvd = str(run.files["path"])
        assert seen[pvd]["times"] == pytest.approx([0.0] + list(run.result.load_factors))
        assert len(seen[pvd]["times"]) == len(run.result.states) + 1
        assert "load_factor" in seen[pvd]["arrays"]
    arch = runs["arch_arclength"]
    pvd = str(arch.files["path"])
    # an arc-length path: over the load factor while it rises, else over the step number (frames in path order)
    lam = [0.0] + list(arch.result.load_factors)
    rising = all(b > a for a, b in zip(lam, lam[1:]))
    assert seen[pvd]["times"] == pytest.approx(lam if rising else list(range(len(lam))))
    assert "load_factor" in seen[pvd]["arrays"]


@pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian: apt-get install xvfb); ParaView "
                    "cannot render without X")
def test_paraview_renders_the_demo_load_path_headless(written):
    from PIL import Image

    _, _, image = written
    pixels = np.asarray(Image.open(image).convert("RGB")).astype(int)
    assert pixels.shape == (400, 640, 3)
    colours = np.unique((pixels[..., 0] << 16) | (pixels[..., 1] << 8) | pixels[..., 2])
    assert len(colours) > 20                                 # a coloured tube and a scalar bar, not a blank view
