"""`run_episode`: one policy on one environment, with the decision and the cost after every step."""

from __future__ import annotations

from dataclasses import dataclass, field

from ._belief import entropy_bits

__all__ = ["Episode", "run_episode"]


@dataclass
class Episode:
    """What one episode did: the sources chosen, and after each step (index 0 = before any) the cost spent, the
    posterior's mean entropy per factor and its decision (``None`` without a belief model)."""

    actions: list[str] = field(default_factory=list)
    costs: list[float] = field(default_factory=list)
    entropies: list[float] = field(default_factory=list)
    decisions: list = field(default_factory=list)
    confidences: list[float] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    stopped: bool = False

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    def decision_at(self, k: int):
        """The decision after at most ``k`` actions (the last one where the episode ended earlier)."""
        return self.decisions[min(k, len(self.decisions) - 1)]


def run_episode(env, policy, *, seed: int | None = None, options: dict | None = None) -> Episode:
    """Run ``policy`` on ``env`` from ``env.reset(seed=seed, options=options)`` until it ends."""
    _, info = env.reset(seed=seed, options=options)
    policy.reset(env.np_random)
    belief = getattr(env, "belief", None)
    episode = Episode()

    def record(info):
        episode.costs.append(float(info["cost"]))
        posterior = info.get("posterior")
        if posterior is not None:
            episode.entropies.append(float(entropy_bits(posterior).mean()))
            episode.decisions.append(belief.predict(posterior))
            episode.confidences.append(float(posterior.max(axis=-1).min()))

    record(info)
    while True:
        action = policy.choose(info, env)
        _, reward, terminated, truncated, info = env.step(action)
        episode.rewards.append(float(reward))
        if info.get("stopped"):
            episode.stopped = True
            break
        if "refused" in info:
            break
        episode.actions.append(info["source"])
        record(info)
        if terminated or truncated:
            break
    return episode
