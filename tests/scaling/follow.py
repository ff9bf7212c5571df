"""``python follow.py COLLECTOR``: two workers of ``algo.collector=COLLECTOR`` act with the learner's weights.

Run as its own process by tests/scaling/test_collectors.py (Ray reads its address settings when imported).
Exits 0 when every check holds; an AssertionError otherwise.
"""

from __future__ import annotations

import sys

import torch

from rbplatform.train.config import resolve
from rbplatform.train.configs import compose
from rbplatform.train.ppo import make_collector
from rbplatform.train.setup import build_setup, build_trainee

CORRIDOR = [
    "experiment=corridor_back",
    "progress=false",
    "eval.episodes=0",
    "env.num_envs=4",
    "algo.collector_workers=2",
    "logger.tracking_uri=sqlite:///unused.db",
]


def _log_prob(agent, batch) -> torch.Tensor:
    with torch.no_grad():
        return agent.policy.get_dist(batch).log_prob(batch["action"])


def main(collector_name: str) -> None:
    cfg = resolve(compose([*CORRIDOR, f"algo.collector={collector_name}"]))
    setup = build_setup(cfg)
    agent = build_trainee(cfg, setup)
    collector = make_collector(cfg, setup, agent, frames=3 * 512, seed=1)
    try:
        batches = iter(collector)
        first = next(batches)
        assert first.shape == (2, 2, 128), first.shape  # 2 workers x 2 sub-environments x 128 steps
        assert torch.allclose(first["action_log_prob"], _log_prob(agent, first), atol=1e-5)
        with torch.no_grad():  # what an update does to the learner's weights
            for p in agent.network.parameters():
                p.add_(torch.randn_like(p))
        collector.update_policy_weights_()
        second = next(batches)
        assert torch.allclose(second["action_log_prob"], _log_prob(agent, second), atol=1e-5)
        # and the first batch's actions are no longer the policy's: the check above could tell
        assert not torch.allclose(first["action_log_prob"], _log_prob(agent, first), atol=1e-3)
    finally:
        collector.shutdown()
    print(f"follow: {collector_name}: the workers act with the learner's weights")


if __name__ == "__main__":
    main(sys.argv[1])
