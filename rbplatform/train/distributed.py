"""Distributed collection (``algo.collector``): torchrl's collectors whose environment workers run in other
processes or on other machines while the learner stays in this one.

- ``distributed``: torchrl's ``DistributedCollector`` (synchronous, ``torch.distributed`` over gloo), its
  workers started on this machine by torchrl's ``mp`` launcher — nothing to install;
- ``ray``: torchrl's ``RayCollector`` (synchronous), its workers Ray actors of one CPU each on the Ray
  cluster named by ``RAY_ADDRESS`` (unset: a Ray instance started for the run on this machine).

Each of the ``algo.collector_workers`` workers steps ``env.num_envs / workers`` sub-environments with its
own copy of the policy; every batch gathers ``frames_per_batch / workers`` frames from each, and the
learner's weights go to all of them after each update. docs/scaling.md has what this costs here.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable, Sequence
from typing import Any

from rbplatform.errors import RbpError
from rbplatform.train.config import COLLECTORS


class CollectorError(RbpError):
    """A distributed collector that cannot start (a backend missing, no cluster)."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dense(batch: Any) -> Any:
    """The workers' batches as one dense tensordict (they arrive stacked lazily, in a reused buffer)."""
    return batch.contiguous()


def distributed_collector(
    backend: str,
    factories: Sequence[Callable[[], Any]],
    policy: Any,
    worker_kwargs: dict[str, Any],
    **common: Any,
):
    """The ``backend`` collector over one worker per factory; ``worker_kwargs`` go to each worker's own
    ``Collector``, ``common`` (frames per batch, total frames, exploration) to the distributed one."""
    from torchrl.collectors import Collector

    if backend == "distributed":
        from torchrl.collectors.distributed import DistributedCollector

        return DistributedCollector(
            list(factories),
            policy,
            collector_class=Collector,
            collector_kwargs=worker_kwargs,
            sync=True,
            launcher="mp",
            backend="gloo",
            tcp_port=_free_port(),
            postproc=_dense,
            **common,
        )
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise CollectorError(
                "algo.collector=ray: Ray is not installed (pip install 'rbplatform[ray]')"
            ) from None
        from torchrl.collectors.distributed import RayCollector

        address = os.environ.get("RAY_ADDRESS")
        return RayCollector(
            list(factories),
            policy,
            collector_class=Collector,
            collector_kwargs=worker_kwargs,
            sync=True,
            ray_init_config={"address": address} if address else {"num_cpus": len(factories)},
            remote_configs={"num_cpus": 1, "num_gpus": 0},
            postproc=_dense,
            **common,
        )
    raise CollectorError(f"algo.collector={backend!r}: must be one of {', '.join(COLLECTORS)}")
