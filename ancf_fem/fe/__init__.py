"""The finite-element layer: the element family, beams, sections, materials, quadrature, supports, assembly and rotations."""
