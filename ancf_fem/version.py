"""The package version, in one place below every layer that reports it (result.json); pyproject.toml states
the same string."""
__version__ = "0.1.0"
