"""The scene of examples/scenes/frame_static.toml built in Python, checked against the file, and run:
an L-shaped steel frame under its own weight, a line load and a tip force."""
import sys
from pathlib import Path

import ancf_fem as af
from ancf_fem.app.cli import summary
from ancf_fem.app.scene import Analysis, Effects, Load, Output, Scene, Straight, Support

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/frame_static")

scene = Scene(
    title="L-frame under gravity, a line load and a tip force",
    materials={"steel": af.Material(E=2.1e11, nu=0.3, rho=7850.0)},
    sections={"post": af.Rectangle(width=0.04, height=0.04), "arm": af.Circle(diameter=0.025)},
    beams=[
        Straight(name="post", start=(0, 0, 0), end=(0, 0, 1), elements=8, section="post", material="steel"),
        Straight(name="arm", start=(0, 0, 1), end=(0.8, 0, 1), elements=8, section="arm", material="steel"),
    ],
    supports=[
        Support(kind="clamp", beam="post", at="start"),
        # a rigid joint at a right angle: the arm's gradients follow the post's (slope discontinuity)
        Support(kind="connect", beam="post", at="end", to="arm", to_at="start"),
    ],
    loads=[
        Load(kind="force", beam="arm", at="end", vector=(0, 1500, -3000)),
        Load(kind="line_load", beam="arm", vector=(0, 0, -200)),
    ],
    effects=Effects(elastic="continuum", poisson=True, shear=True, gravity=(0, 0, -9.81)),
    analysis=Analysis(kind="static", load_steps=10),
    output=Output(directory=str(out), stem="frame"),
)

# the file says the same (up to where the results go)
from_file = Scene.from_toml(Path(__file__).parent / "scenes" / "frame_static.toml")
from_file.output.directory = scene.output.directory
scene.validate()
assert from_file.to_dict() == scene.to_dict(), "examples/scenes/frame_static.toml and this script disagree"

run = scene.run()
print(summary(run))
print("arm tip:", run.position("arm", "end"))
