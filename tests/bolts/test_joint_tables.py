"""The jointly tabulated bolt step (the CPU path when the joint state space is small) against the others."""

from __future__ import annotations

import pytest
import torch

from rbplatform import bolt_tables
from rbplatform.bolt_tables import BoltTables
from rbplatform.bolts import Bolt, MultiBolt

GROUP = [
    Bolt([("F(a & X F b)", 1.0), ("G(a -> X b)", 0.25)], mode="every_step", name="first"),
    Bolt([("!c U b", 2.0)], mode="on_accept", violation=-1.0, name="second"),
    Bolt([("a", 1.0), ("G(a -> X b)", 1.0), ("F c", 1.0)], mode="shaping", name="third"),
]


@pytest.mark.parametrize("stop", [False, True])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64, torch.float16])
@pytest.mark.parametrize("n_bolts", [1, 3])
def test_joint_step_equals_the_tabulated_bolt_steps(stop, dtype, n_bolts) -> None:
    group = list(GROUP[:n_bolts])
    if stop:
        group[-1] = Bolt([("!c U b", 2.0)], violation=-1.0, terminate_on_violation=True, name="stopper")
    tables = BoltTables(MultiBolt(group))
    assert tables._joint is not None and tables._product is not None
    gen = torch.Generator().manual_seed(1)
    batch = (4, 5)
    k = len(tables.multibolt.atoms)
    state = tables.initial.expand(*batch, n_bolts).clone()
    stopped = 0
    for step in range(40):
        fluents = torch.rand(*batch, k, generator=gen) > 0.5
        done = torch.rand(*batch, 1, generator=gen) > 0.8
        terminated = done & (torch.rand(*batch, 1, generator=gen) > 0.5)
        joint = tables.step(state, fluents, done, terminated, dtype)
        ends = done if tables.truncation_ends else terminated  # a terminal-paying bolt ends the trace
        product = tables._step_product(state, fluents, done, ends, dtype)
        for name in ("state", "onehot", "reward", "total", "satisfied", "violated", "stop"):
            a, b = getattr(joint, name), getattr(product, name)
            assert a.dtype == b.dtype and torch.equal(a, b), (step, name)
        stopped += int(joint.stop.sum())
        state = torch.where(done | joint.stop, tables.initial, joint.state)
    assert (stopped > 0) == stop


def test_a_joint_table_over_the_memory_cap_is_not_built(monkeypatch) -> None:
    monkeypatch.setattr(bolt_tables, "JOINT_MAX_BYTES", 1000)
    tables = BoltTables(MultiBolt(GROUP))
    assert tables._joint is None and tables._product is not None
    state = tables.initial.expand(2, 3).clone()
    out = tables.step(state, torch.ones(2, len(tables.multibolt.atoms), dtype=torch.bool))
    assert torch.equal(
        out.state,
        tables._step_numpy(
            state,
            torch.ones(2, 3, dtype=torch.bool),
            *[torch.zeros(2, 1, dtype=torch.bool)] * 2,
            torch.float64,
        ).state,
    )
