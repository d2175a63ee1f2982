"""`plot_exploration`: score against the number of EPs/touches allowed, one line per policy, baselines beside."""

from __future__ import annotations

__all__ = ["plot_exploration"]


def plot_exploration(results, metric: str | None = None, *, ax=None):
    """Pooled score (CI shaded) of every policy at every budget, where it ended marked, chance and majority.

    Returns the matplotlib Figure (:func:`hapticlearn.plotting.save_figure` writes it).
    """
    from ..plotting import plot_curve

    metric = metric or results.record["scoring"][0]
    curves = results.curves[results.curves["metric"] == metric]
    budgets = sorted(curves["budget"].unique())
    by_policy = {p: t.set_index("budget").loc[budgets] for p, t in curves.groupby("policy", sort=False)}
    base = results.baselines[results.baselines["metric"] == metric].set_index("baseline")["value"]
    fig = plot_curve(
        budgets,
        {p: t["value"].to_numpy() for p, t in by_policy.items()},
        low={p: t["ci_low"].to_numpy() for p, t in by_policy.items()},
        high={p: t["ci_high"].to_numpy() for p, t in by_policy.items()},
        chance=float(base.get("chance")),
        majority=float(base.get("majority")),
        xlabel="actions allowed (EPs / touches / looks)",
        ylabel=f"{metric} ({results.record['data']} data, held-out objects)",
        title=f"{results.record['task']['name']}: exploration policies ({results.record['protocol_name']})",
        ax=ax,
    )
    axis = fig.axes[0]
    final = results.final[results.final["metric"] == metric]
    axis.scatter(final["mean_actions"], final["value"], marker="*", s=120, color="k", zorder=5,
                 label="where each policy ended (mean actions used)")
    axis.legend(fontsize=7)
    return fig
