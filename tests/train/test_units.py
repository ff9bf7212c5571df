"""Exact behaviour of the small parts: episode statistics, intervals, flattening, the shared-forward memo."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from rbplatform.agents.base import SharedForward
from rbplatform.train.config import flatten
from rbplatform.train.configs import group_options
from rbplatform.train.stats import EpisodeStats, wilson_interval


def _batch(reward, done, success, bolt_reward=None, satisfied=None):
    n, t = len(reward), len(reward[0])
    nxt = {
        "reward": torch.tensor(reward, dtype=torch.float32).unsqueeze(-1),
        "done": torch.tensor(done).unsqueeze(-1),
        "success": torch.tensor(success).unsqueeze(-1),
    }
    if bolt_reward is not None:
        nxt["bolt_reward"] = torch.tensor(bolt_reward, dtype=torch.float32)
        nxt["bolt_satisfied"] = torch.tensor(satisfied)
    return TensorDict({"next": TensorDict(nxt, [n, t])}, [n, t])


def test_episode_stats_carry_returns_across_batches():
    stats = EpisodeStats(n_bolts=1)
    # env 0 ends at t=1 of batch 1 and again at t=0 of batch 2; env 1 runs through both
    b1 = _batch(
        reward=[[0.0, 1.5], [0.5, 0.0]],
        done=[[False, True], [False, False]],
        success=[[False, True], [False, False]],
        bolt_reward=[[[0.0], [0.5]], [[0.5], [0.0]]],
        satisfied=[[[False], [True]], [[False], [False]]],
    )
    ep = stats.update(b1)
    assert len(ep) == 1
    assert ep.env_return.tolist() == [1.0]  # 1.5 total minus 0.5 from the bolt
    assert ep.bolt_return.tolist() == [[0.5]]
    assert ep.length.tolist() == [2]
    assert ep.success.tolist() == [True]
    assert ep.bolt_satisfied.tolist() == [[True]]
    b2 = _batch(
        reward=[[0.0, 0.0], [0.0, 2.0]],
        done=[[True, False], [False, True]],
        success=[[False, False], [False, False]],
        bolt_reward=[[[0.0], [0.0]], [[0.0], [1.0]]],
        satisfied=[[[False], [False]], [[False], [True]]],
    )
    ep = stats.update(b2)
    assert ep.length.tolist() == [1, 4]
    assert ep.env_return.tolist() == [0.0, 1.0]  # env 1: (0.5 + 2.0) - (0.5 + 1.0)
    assert ep.bolt_satisfied.tolist() == [[False], [True]]
    assert ep.bolt_possible.tolist() == [[True], [True]]


def test_wilson_interval():
    low, high = wilson_interval(10, 10)
    assert high == 1.0 and low == pytest.approx(0.7225, abs=1e-4)
    low, high = wilson_interval(50, 100)
    assert low == pytest.approx(0.4038, abs=1e-4) and high == pytest.approx(0.5962, abs=1e-4)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_flatten_config():
    data = {"a": {"b": 1, "c": []}, "specs": [{"name": "x"}, 3], "e": {}}
    assert dict(flatten(data)) == {"a.b": 1, "a.c": "[]", "specs.0.name": "x", "specs.1": 3, "e": "{}"}


def test_shared_forward_reuses_only_an_identical_pass():
    calls = []

    class Net(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.lin = torch.nn.Linear(3, 2)

        def forward(self, x):
            calls.append(1)
            out = self.lin(x)
            return out, out.sum(-1, keepdim=True)

    shared = SharedForward(Net())
    x = torch.randn(4, 3)
    a = shared(x)
    b = shared(x)
    assert len(calls) == 1 and a[1] is b[1]  # the critic reuses the actor's pass
    shared(x.clone())
    assert len(calls) == 2  # other tensors: a fresh pass
    with torch.no_grad():
        shared.network.lin.weight.add_(1.0)
    c = shared(x)
    assert len(calls) == 3  # the parameters changed
    assert torch.allclose(c[0], shared.network(x)[0])
    x.mul_(2.0)
    shared(x)
    assert len(calls) == 5  # the input was modified in place (one more call above for the check)


def test_instruction_gru_reads_each_mission_once_and_matches_a_fresh_pass():
    from rbplatform.agents.babyai import InstructionGRU

    torch.manual_seed(0)
    gru = InstructionGRU(vocab_size=40, word_dim=8, hidden=16)
    tokens = torch.tensor([[2, 3, 4, 5, 0, 0], [2, 3, 6, 0, 0, 0], [2, 3, 4, 5, 0, 0]])
    with_grad = gru(tokens)
    assert torch.equal(with_grad[0], with_grad[2])
    one = gru._encode(torch.tensor([[2, 3, 6]]))  # padding does not change the encoding
    assert torch.allclose(with_grad[1], one[0], atol=1e-6)
    with torch.no_grad():
        cached = gru(tokens)
        assert len(gru._cache) == 2
        assert torch.allclose(cached, with_grad)
        gru.gru.bias_hh_l0.add_(0.5)  # new parameters: the cache is rebuilt
        assert torch.allclose(gru(tokens), gru._encode(tokens[:, :4]))


def test_babyai_network_accepts_any_leading_batch_shape():
    from rbplatform.agents.babyai import BabyAINetwork

    net = BabyAINetwork(n_actions=7, vocab_size=40, automaton_dim=3)
    image = torch.randint(0, 6, (4, 5, 7, 7, 3), dtype=torch.uint8)
    mission = torch.zeros(4, 5, 10, dtype=torch.int64)
    mission[..., :3] = torch.tensor([2, 3, 4])
    onehot = torch.nn.functional.one_hot(torch.randint(0, 3, (4, 5)), 3).float()
    logits, value = net(image, mission, onehot)
    assert logits.shape == (4, 5, 7) and value.shape == (4, 5, 1)
    flat_logits, _ = net(image.reshape(20, 7, 7, 3), mission.reshape(20, 10), onehot.reshape(20, 3))
    assert torch.allclose(flat_logits.reshape(4, 5, 7), logits, atol=1e-6)


def test_cell_embedding_is_the_bag_sum_and_its_gradient():
    from rbplatform.agents.babyai import CellBagOfWords

    torch.manual_seed(0)
    cells = CellBagOfWords(8)
    image = torch.randint(0, 20, (5, 7, 7, 3), dtype=torch.uint8)  # values past the table are clamped
    ids = image.long().clamp(0, 15) + cells.offsets
    bag = cells.embedding(ids.reshape(-1, 3)).reshape(5, 7, 7, 8).permute(0, 3, 1, 2)
    out = cells(image)
    assert out.shape == (5, 8, 7, 7) and torch.allclose(out, bag, atol=1e-6)
    (grad_ours,) = torch.autograd.grad(out.square().sum(), cells.embedding.weight)
    (grad_bag,) = torch.autograd.grad(bag.square().sum(), cells.embedding.weight)
    assert torch.allclose(grad_ours, grad_bag, atol=1e-5)


@pytest.mark.parametrize("length", [6, 40])  # packed into one int64 / the row-wise unique
def test_distinct_missions_match_torch_unique(length):
    from rbplatform.agents.babyai import InstructionGRU

    torch.manual_seed(1)
    gru = InstructionGRU(vocab_size=56, word_dim=4, hidden=4)
    tokens = torch.randint(0, 56, (200, length))
    tokens[::2] = tokens[1]
    tokens[5, 0] = 99  # out of the vocabulary: clamped by the GRU's embedding as well
    distinct, rows = gru._distinct(tokens)
    assert torch.equal(distinct[rows], tokens)
    assert len(distinct) == len(torch.unique(tokens, dim=0))


def test_stem_pools_before_relu_exactly_as_relu_then_pool():
    from rbplatform.agents.babyai import BabyAINetwork

    torch.manual_seed(2)
    net = BabyAINetwork(n_actions=7, vocab_size=40)
    image = torch.randint(0, 12, (16, 7, 7, 3), dtype=torch.uint8)
    cells, conv, pool, relu = net.stem
    assert isinstance(pool, torch.nn.MaxPool2d) and isinstance(relu, torch.nn.ReLU)
    features = conv(cells(image))
    ours = net.stem(image)
    reference = pool(relu(features))
    assert torch.equal(ours, reference)
    probe = torch.randn_like(ours)
    grads_ours = torch.autograd.grad((ours * probe).sum(), list(net.stem.parameters()))
    grads_ref = torch.autograd.grad((reference * probe).sum(), list(net.stem.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(grads_ours, grads_ref, strict=True))


@pytest.mark.parametrize("view", [7, 9])
def test_minigrid_convolutions_compute_the_baselines_layers(view):
    """Pool before ReLU and the spanning convolution as a matmul: the baselines' function and gradients."""
    from torch import nn

    from rbplatform.agents.minigrid import MiniGridNetwork, SpanningConv2d

    torch.manual_seed(4)
    conv = MiniGridNetwork(7, view=(view, view)).conv
    c1, c2, c3 = conv[0], conv[3], conv[5]
    assert isinstance(c3, SpanningConv2d) and set(conv.state_dict()) == {
        f"{i}.{p}" for i in (0, 3, 5) for p in ("weight", "bias")
    }

    def baseline(x):  # rl-starter-files: conv, ReLU, pool, conv, ReLU, conv, ReLU
        h = nn.functional.max_pool2d(torch.relu(c1(x)), 2)
        return torch.relu(nn.functional.conv2d(torch.relu(c2(h)), c3.weight, c3.bias)).flatten(1)

    x = torch.randint(0, 11, (32, 3, view, view)).float()
    ours, reference = conv(x), baseline(x)
    assert torch.allclose(ours, reference, atol=1e-5)
    probe = torch.randn_like(ours)
    grads = torch.autograd.grad((ours * probe).sum(), list(conv.parameters()))
    expected = torch.autograd.grad((reference * probe).sum(), list(conv.parameters()))
    assert all(torch.allclose(a, b, atol=1e-4) for a, b in zip(grads, expected, strict=True))


def test_minigrid_agent_on_a_bolted_babyai_env(make_cfg):
    from rbplatform import plugins
    from rbplatform.train.config import resolve
    from rbplatform.train.setup import build_setup

    cfg = resolve(make_cfg("experiment=open_box", "agent=minigrid", "env.num_envs=4"))
    env = build_setup(cfg).make_env(seed=0)
    make = plugins.load("agents", "minigrid")
    td = env.reset()
    for text in (False, True):
        torch.manual_seed(0)
        agent = make(env.observation_spec, env.action_spec, text=text)
        out = agent.value(agent.policy(td.clone()))
        assert out["logits"].shape == (4, 7) and out["state_value"].shape == (4, 1)
        assert out["action"].shape == (4,)
        # the automaton one-hot reaches the heads: another automaton state, another value
        other = td.clone()
        other["automaton_onehot"] = other["automaton_onehot"].roll(1, -1)
        assert not torch.allclose(agent.value(other)["state_value"], out["state_value"])
    with pytest.raises(Exception, match="at least 7x7"):
        from rbplatform.agents.minigrid import MiniGridNetwork

        MiniGridNetwork(7, view=(5, 5))


@pytest.mark.parametrize("agent_override", ["agent=minigrid", "agent=babyai", "agent.options.memory=8"])
def test_the_sampler_acts_exactly_as_the_probabilistic_actor(make_cfg, agent_override):
    """Same random state, same draws: actions, log-probs, logits (and the next memory), in every mode."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from rbplatform.train.config import resolve
    from rbplatform.train.setup import build_agent, build_setup

    cfg = resolve(make_cfg("experiment=open_box", agent_override, "env.num_envs=64"))
    setup = build_setup(cfg)
    agent = build_agent(cfg, setup.make_env(num_envs=1, seed=0))
    assert agent.acting_policy is agent.sampler
    td = agent.wrap_env(setup.make_env(seed=0)).reset()
    with torch.no_grad():
        for mode in (ExplorationType.RANDOM, ExplorationType.DETERMINISTIC):
            with set_exploration_type(mode):
                torch.manual_seed(3)
                expected = agent.policy(td.clone())
                torch.manual_seed(3)
                got = agent.sampler(td.clone())
            assert set(got.keys(True)) == set(expected.keys(True))
            for key in expected.keys(True, True):
                assert torch.equal(got[key], expected[key]), (mode, key)
            greedy = got["action"] == got["logits"].argmax(-1)
            assert greedy.all() if mode is ExplorationType.DETERMINISTIC else not greedy.all()


def test_minibatches_carry_what_the_loss_reads_and_give_the_same_loss(make_cfg):
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value import GAE

    from rbplatform import plugins
    from rbplatform.train.config import resolve
    from rbplatform.train.ppo import minibatch_keys
    from rbplatform.train.setup import build_setup

    cfg = resolve(make_cfg("experiment=open_box", "agent=minigrid", "env.num_envs=2"))
    env = build_setup(cfg).make_env(seed=0)
    agent = plugins.load("agents", "minigrid")(env.observation_spec, env.action_spec)
    with torch.no_grad():
        data = env.rollout(20, agent.policy, break_when_any_done=False)
    loss = ClipPPOLoss(agent.policy, agent.value, functional=False)
    with torch.no_grad():
        GAE(gamma=0.99, lmbda=0.95, value_network=agent.value, deactivate_vmap=True)(data)
    keys = minibatch_keys(loss)
    assert "advantage" in keys and "value_target" in keys
    assert not any(isinstance(k, tuple) and k[0] == "next" for k in keys)
    flat = data.reshape(-1)
    idx = torch.arange(0, 40, 3)
    full, cut = loss(flat[idx]), loss(flat.select(*keys)[idx])
    for term in ("loss_objective", "loss_critic", "loss_entropy"):
        assert torch.equal(full[term], cut[term])


def test_memory_unrolled_over_chunks_recomputes_what_the_collector_sampled(make_cfg):
    """The loss sees the policy the collector ran: resets inside chunks, states carried across chunks."""
    from torchrl.collectors import Collector
    from torchrl.envs.utils import ExplorationType

    from rbplatform.agents.base import unrolled
    from rbplatform.keys import RECURRENT_STATE
    from rbplatform.train.config import resolve
    from rbplatform.train.setup import build_agent, build_setup

    cfg = resolve(
        make_cfg(
            "experiment=open_box", "agent.options.memory=8", "env.num_envs=4", "+env.options.max_steps=7"
        )
    )
    setup = build_setup(cfg)
    agent = build_agent(cfg, setup.make_env(num_envs=1, seed=0))
    env = agent.wrap_env(setup.make_env(seed=0))
    collector = Collector(
        env,
        agent.policy,
        frames_per_batch=4 * 24,
        total_frames=4 * 24,
        exploration_type=ExplorationType.RANDOM,
    )
    data = next(iter(collector))
    collector.shutdown()
    init = data["is_init"].squeeze(-1)
    assert init[:, 1:].any()  # episodes started inside the batch (max_steps=7)
    assert (data[RECURRENT_STATE][init] == 0).all() and data[RECURRENT_STATE][~init].abs().sum() > 0
    chunks = data.reshape(-1, 6)  # 4 chunks of 6 consecutive frames per env
    with unrolled(agent.network):
        dist = agent.policy.get_dist(chunks.clone())
    assert torch.allclose(dist.log_prob(chunks["action"]), chunks["action_log_prob"], atol=1e-5)
    # and the unroll really carries the state: from zeros at every chunk start the result differs
    zeroed = chunks.clone()
    zeroed[RECURRENT_STATE] = torch.zeros_like(zeroed[RECURRENT_STATE])
    with unrolled(agent.network):
        other = agent.policy.get_dist(zeroed).log_prob(chunks["action"])
    assert not torch.allclose(other, chunks["action_log_prob"], atol=1e-5)


def test_annealing_is_linear_in_frames_and_reaches_the_final_value():
    from rbplatform.train.ppo import annealed

    assert annealed(1e-3, None, 5_000, 10_000) == 1e-3  # no final value: constant
    assert annealed(1e-3, 0.0, 0, 10_000) == 1e-3
    assert annealed(1e-3, 0.0, 5_000, 10_000) == pytest.approx(5e-4)
    assert annealed(0.01, 0.002, 20_000, 10_000) == pytest.approx(0.002)  # held after anneal_frames


def test_training_applies_the_schedules_per_update(make_cfg, tmp_path):
    from rbplatform.train.config import resolve
    from rbplatform.train.ppo import train

    cfg = resolve(
        make_cfg(
            "env=corridor",
            "agent=mlp",
            "fluents=corridor",
            "algo.frames_per_batch=256",
            "algo.minibatch_size=128",
            "algo.total_frames=1024",
            "algo.lr_final=0.0",
            "algo.entropy_coeff_final=0.0",
            "progress=false",
        )
    )
    result = train(cfg, tmp_path, progress=False)
    lrs = [h["train/lr"] for h in result.history]
    entropies = [h["train/entropy_coeff"] for h in result.history]
    lr, ent = cfg.algo.lr, cfg.algo.entropy_coeff
    assert lrs == pytest.approx([lr, 0.75 * lr, 0.5 * lr, 0.25 * lr])  # set before each update's losses
    assert entropies == pytest.approx([ent, 0.75 * ent, 0.5 * ent, 0.25 * ent])


def test_a_recurrence_that_does_not_divide_the_batch_is_a_config_error(make_cfg, tmp_path):
    from rbplatform.train.config import ConfigError, resolve
    from rbplatform.train.ppo import train

    cfg = resolve(make_cfg("agent.options.memory=8", "algo.recurrence=7", "progress=false"))
    with pytest.raises(ConfigError, match=r"algo.recurrence=7 must divide .* \(128\)"):
        train(cfg, tmp_path, progress=False)


def test_update_threads_share_the_cores_and_refuse_nonsense(monkeypatch, make_cfg):
    import os

    from rbplatform.train.config import ConfigError, resolve
    from rbplatform.train.ppo import torch_threads, update_threads

    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: set(range(8)), raising=False)
    assert update_threads("auto") == 2 and update_threads("auto", parallel_jobs=8) == 1
    assert update_threads("auto", parallel_jobs=4) == 2 and update_threads(3) == 3
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 1}, raising=False)
    assert update_threads("auto", parallel_jobs=2) == 1
    for bad in ("0", "two", "null", "true"):
        with pytest.raises(ConfigError, match="update_threads="):
            resolve(make_cfg(f"update_threads={bad}"))
    before = torch.get_num_threads()
    with torch_threads(before + 1):
        assert torch.get_num_threads() == before + 1
    assert torch.get_num_threads() == before


PRESETS = group_options("experiment")  # rbplatform's presets and the installed config packages'


@pytest.mark.parametrize("preset", PRESETS)
def test_every_experiment_preset_builds_and_steps(make_cfg, preset):
    from rbplatform.train.config import resolve
    from rbplatform.train.setup import build_setup

    cfg = resolve(make_cfg(f"experiment={preset}", "env.num_envs=2"))
    setup = build_setup(cfg)  # the bolts' sentences translated and compiled
    env = setup.make_env(seed=0)
    td = env.rand_step(env.reset())
    assert td["next", "reward"].shape == (2, 1)
    if setup.bolts:
        assert td["next", "automaton_onehot"].sum(-1).eq(len(setup.bolts)).all()
    if preset == "pick_place_long":
        assert setup.bolt_names == ["key_to_box"]
        assert {e.unwrapped.max_steps for e in env.base_env.envs} == {256}
    env.close()
