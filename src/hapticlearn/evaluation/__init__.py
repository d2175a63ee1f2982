"""Honest evaluation: object-aware splits, a guard against objects straddling train and test, metrics."""

from ._splits import ObjectOverlapError, check_object_disjoint, object_train_test_split

__all__ = ["ObjectOverlapError", "check_object_disjoint", "object_train_test_split"]
