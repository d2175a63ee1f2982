"""Every figure hapticlearn draws, in one place: scores, confusion matrices, per-label F1, curves, recordings.

matplotlib is imported only when a function is called (``import hapticlearn`` stays light). Each function
returns the :class:`~matplotlib.figure.Figure` it drew on (MNE's habit); pass ``ax=`` to draw into your own axes.
:func:`save_figure` writes a figure atomically and closes it. :func:`make_viewer` writes an interactive,
self-contained HTML page (plotly) for browsing the trials of a corpus.
"""

from ._base import save_figure
from ._confusion import plot_confusion, plot_confusion_matrix
from ._curves import plot_accuracy_vs_touches, plot_curve, plot_learning_curve
from ._labels import label_f1, plot_label_f1
from ._scores import plot_scores, score_table
from ._trial import plot_trial
from ._viewer import make_viewer

__all__ = [
    "label_f1",
    "make_viewer",
    "plot_accuracy_vs_touches",
    "plot_confusion",
    "plot_confusion_matrix",
    "plot_curve",
    "plot_label_f1",
    "plot_learning_curve",
    "plot_scores",
    "plot_trial",
    "save_figure",
    "score_table",
]
