"""Fluent traces of evaluation episodes, for learning bolts from them (``rbp-eval --record``).

Each episode gives one line of a trace file (:mod:`rbplatform.learning`): the bolts' fluents after each
action over their atoms (the run's bolts and the observed ones), labelled by the level's success. The
environment keeps the fluents in its output for this (``make_env(..., keep_fluents=True)``); agents never
read them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from rbplatform.keys import FLUENTS, SUCCESS
from rbplatform.learning import trace_line


class TraceRecorder:
    """Per sub-environment, the fluents of the episode going on; a line for each kept episode's end."""

    def __init__(self, atoms: Sequence[str], n_envs: int):
        self.atoms = tuple(atoms)
        self._steps: list[list[np.ndarray]] = [[] for _ in range(n_envs)]
        self.lines: list[str] = []

    def observe(self, next_td: TensorDictBase, keep: torch.Tensor) -> None:
        """One step of every sub-environment (``next_td``: after the action); an episode that ends here is
        written if ``keep`` says so for its sub-environment."""
        fluents = next_td[FLUENTS].reshape(len(self._steps), len(self.atoms)).cpu().numpy()
        done = next_td["done"].reshape(-1).tolist()
        success = next_td[SUCCESS].reshape(-1).tolist()
        for i, steps in enumerate(self._steps):
            steps.append(np.flatnonzero(fluents[i]))
            if done[i]:
                if bool(keep[i]):
                    trace = [[self.atoms[j] for j in step] for step in steps]
                    self.lines.append(trace_line(trace, bool(success[i])))
                self._steps[i] = []
