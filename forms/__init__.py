"""The physics of ancf-fem as scikit-fem forms: each module one effect (mass, loads, elastic energies)."""
