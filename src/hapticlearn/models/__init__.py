"""Classical learners of the papers as scikit-learn estimators; neural models live in ``models.torch``."""

__all__: list[str] = []
