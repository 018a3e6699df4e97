"""Input and output: VTK/.pvd, pictures, result.json, streamed histories, atomic writes, the scene schema, progress."""
