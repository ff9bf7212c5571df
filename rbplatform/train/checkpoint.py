"""Checkpoints: everything a killed run needs to continue, written atomically every N updates.

A checkpoint holds the network and optimiser states, the update/frame/episode counters, the random
generators, the learning-curve history, the resolved config and the MLflow run id — so ``rbp-train
resume=<dir or file>`` continues the same MLflow run from the step after the checkpoint.
"""

from __future__ import annotations

import os
import random
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rbplatform.errors import RbpError

FORMAT = 1
LAST = "last.pt"


class CheckpointError(RbpError):
    """A checkpoint that does not exist or cannot be read."""


@dataclass
class Checkpoint:
    """One saved training state."""

    config: dict[str, Any]
    network: dict[str, Any]
    optimizer: dict[str, Any]
    update: int = 0
    frames: int = 0
    episodes: int = 0
    run_id: str | None = None
    history: list[dict[str, float]] = field(default_factory=list)
    rng: dict[str, Any] = field(default_factory=dict)
    pending_metrics: list[tuple[str, float, int, int]] = field(default_factory=list)
    format: int = FORMAT


def capture_rng() -> dict[str, Any]:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def restore_rng(state: dict[str, Any]) -> None:
    if state:
        torch.set_rng_state(state["torch"])
        np.random.set_state(state["numpy"])
        random.setstate(state["python"])


def save(checkpoint: Checkpoint, directory: str | Path, keep: bool = False) -> Path:
    """Write ``last.pt`` in ``directory`` (atomically: a kill mid-write leaves the previous one)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / LAST
    tmp = path.with_suffix(".tmp")
    torch.save(asdict(checkpoint), tmp)
    os.replace(tmp, path)
    if keep:
        (directory / f"update_{checkpoint.update:06d}.pt").write_bytes(path.read_bytes())
    return path


def find(where: str | Path) -> Path:
    """The checkpoint file ``where`` names: a ``.pt`` file, a checkpoint folder or a run's output folder."""
    where = Path(where)
    for candidate in (where, where / LAST, where / "checkpoints" / LAST):
        if candidate.is_file():
            return candidate
    raise CheckpointError(
        f"no checkpoint at {where} (looked for {where}, {where / LAST} and {where / 'checkpoints' / LAST})"
    )


def load(where: str | Path) -> Checkpoint:
    path = find(where)
    try:
        data = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # a truncated or foreign file
        raise CheckpointError(f"cannot read checkpoint {path}: {type(exc).__name__}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not an rbplatform checkpoint (format {FORMAT})")
    return Checkpoint(**data)
