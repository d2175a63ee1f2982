"""Real datasets: a registry with checksums, a data home, and loaders that return TrialSets."""

__all__: list[str] = []
