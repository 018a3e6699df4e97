"""Post-processing: section forces, fibre stresses, section kinematics and the polynomial view."""
