"""The vectorized element evaluators: energies, forces and tangents over all elements at once."""
