"""The application layer: the scene runner, element choice, studies, the ``ancf`` command, demo, self-checks, peers."""
