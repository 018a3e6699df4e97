"""Fig. 7 of Shabana & Yakoub (section 8): the two one-element shapes from the listed coefficients of eq. 1 (n = 7,
l = 1), converted to the 24 nodal coordinates and back; prints the tables and the round-off of the round trip, and
writes both shapes as VTK tubes and PNG pictures.

The listings have zero y and z terms (a2..a5 = 0), so they define the centre line only (r_y = r_z = 0 would be a
collapsed section). To draw a tube each node gets the library's straight-beam section frame: r_y the unit vector
along Z x r_x, r_z = t x r_y (t = r_x / |r_x|), so the section is normal to the centre line at both nodes; the
section terms of the drawn element then follow from these vectors, its centre-line terms are the listed ones.

The paper's a2 (Fig. 7b) has seven entries for eight terms, [1, -3, 0, 0, 0, 0.77, 0.048]. It is read as one zero
missing among the section terms (a2..a5 = 0, a6 = 0.77, a7 = 0.048), as in b2 and c2, which have zeros there and
their x^2, x^3 terms last; the other reading (a5 = 0.77 on xz) would give the section a z-gradient in one component
only, which a centre-line figure does not have.
"""
import sys
from pathlib import Path

import numpy as np

import ancf_fem as af
from ancf_fem.io import output
from ancf_fem.post.polynomial import coefficients_from_nodal, evaluate_polynomial, nodal_from_coefficients, table

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/figure7")
out.mkdir(parents=True, exist_ok=True)
l = 1.0
FIGURE7 = {
    "7a": ([1, 1, 0, 0, 0, 0, -0.27, 0.018], [1, 1, 0, 0, 0, 0, -0.04, -0.004], [0, 1, 0, 0, 0, 0, -0.11, 0.004]),
    # a2 as listed: [1, -3, 0, 0, 0, 0.77, 0.048]; one zero restored among the section terms (see above)
    "7b": ([1, -3, 0, 0, 0, 0, 0.77, 0.048], [1, -2, 0, 0, 0, 0, -0.02, 0.018], [0, 1, 0, 0, 0, 0, -0.13, 0.002]),
}


def section_frame(r_x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The straight beam's default section vectors for a tangent r_x: y = Z x t / |Z x t|, z = t x y."""
    t = r_x / np.linalg.norm(r_x)
    y = np.cross([0.0, 0.0, 1.0], t)
    if np.linalg.norm(y) < 1e-8:                  # tangent along Z: fall back as the library does
        y = np.cross([0.0, -1.0, 0.0], t)
    y /= np.linalg.norm(y)
    return y, np.cross(t, y)


material = af.Material(E=1e7, nu=0.3, rho=1000.0)
section = af.Circle(diameter=0.08)
models = {}
for name, (a, b, c) in FIGURE7.items():
    e = nodal_from_coefficients(a, b, c, l)
    back = coefficients_from_nodal(e, l)
    err = max(np.abs(np.asarray(u, float) - v).max() for u, v in zip((a, b, c), back))
    print(f"Fig. {name}: coefficients of eq. 1 (l = {l:g})")
    print(table(a, b, c))
    print("nodal coordinates (rows r, r_x, r_y, r_z at x = 0, then at x = l; columns X, Y, Z):")
    print(np.array2string(e.reshape(8, 3), precision=6, suppress_small=True))
    print(f"round trip coefficients -> nodal -> coefficients: max |error| = {err:.2e}")
    f = evaluate_polynomial(a, b, c, np.linspace(0.0, l, 201))
    ds = np.linalg.norm(f.r_x, axis=1)
    print(f"centre line from {f.r[0].round(4).tolist()} to {f.r[-1].round(4).tolist()}, "
          f"length {np.trapezoid(ds, dx=l / 200):.4f}")

    nodes = e.reshape(2, 4, 3).copy()
    for node in nodes:                            # give the collapsed section its reference vectors
        node[2], node[3] = section_frame(node[1])
    beam = af.Beam(f"figure{name}", np.array([0.0, l]), nodes.reshape(2, 12), section, material)
    model = models[name] = af.Model([beam])
    print("the drawn element (centre-line terms as listed, section terms from the frame):")
    print(table(*coefficients_from_nodal(nodes.reshape(24), l)))
    files = output.write_state(model, model.reference_state(), out, f"figure{name}", per_element=32)
    print("wrote", files["tube"], files["line"])
    try:
        print("wrote", output.picture(model, model.reference_state(), out / f"figure{name}.png", title=f"Fig. {name}"))
    except RuntimeError as exc:                  # no off-screen rendering here
        print(f"no PNG: {exc}")
    print()

# output.picture looks along the isometric direction (1, 1, 1), which is Fig. 7a's tangent at x = 0 (7a shows
# end-on there); a side view of both shapes side by side is drawn directly with pyvista
try:
    import pyvista as pv

    from ancf_fem.io.vtk_output import tube_mesh

    plotter = pv.Plotter(off_screen=True, window_size=[1400, 700], shape=(1, 2))
    for i, (name, model) in enumerate(models.items()):
        plotter.subplot(0, i)
        plotter.set_background("white")
        tube = tube_mesh(output.sample(model, model.reference_state(), model.beams[0], per_element=32))
        plotter.add_mesh(pv.from_meshio(tube), color="lightsteelblue")
        plotter.add_text(f"Fig. {name}", position="upper_edge", font_size=12, color="black")
        plotter.show_axes()
        plotter.camera_position = [(4.0, -6.0, 4.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
        plotter.reset_camera()
    plotter.screenshot(str(out / "figure7_side.png"))
    plotter.close()
    print("wrote", out / "figure7_side.png")
except Exception as exc:                          # rendering is optional
    print(f"no side view: {exc}")
