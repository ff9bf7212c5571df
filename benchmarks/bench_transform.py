"""What a BoltTransform adds to collection time, side by side with the same env without it.

    .venv/bin/python benchmarks/bench_transform.py [--rounds 20] [--batches 2] [--docs]

The environment is rbp-babyai's batched ``BabyAI-GoToRedBall-v0`` with 16 sub-environments and the BabyAI
fluent extractor of the bolt's atoms, collected by torchrl's ``Collector`` with a random policy
(frames_per_batch = 16 x 64). Four setups per bolt, identical but for what wraps the env:

* ``env``: the batched env writing ``fluents`` (the extraction cost is the same in all four);
* ``env + no-op transform``: ``TransformedEnv`` around a transform that does nothing (torchrl's wrapper);
* ``env + 5 constant keys``: a transform that drops ``fluents`` and writes five constant tensors shaped
  like the bolt's outputs (torchrl's cost of carrying the keys);
* ``env + BoltTransform``: ``TransformedEnv(env, BoltTransform(bolts))``.

Then the same with the policy training uses (the ``babyai`` FiLM actor-critic of ``rbplatform/agents/``, built
by ``rbplatform.train.setup.build_agent`` for each env's specs and sampling as PPO's collector does), in four
setups: the env writing fluents, that env with a BoltTransform, and the training env of the ``vanilla`` and
the ``open_box`` experiments as ``rbplatform.train.setup.build_setup`` makes them (without a bolt: the bare
env, no fluents, no ``TransformedEnv``; with it: fluents, object presence, ``Compose(SplitPresence,
BoltTransform)``).

Rounds alternate the setups so that load from other processes hits them alike; times are CPU seconds of
this single-threaded process and wall seconds, medians over the rounds, and ratios also as medians of
per-round ratios ("paired").
Also reported: the share of collection time spent inside ``BoltTransform._step`` / ``_reset``. Raw
numbers go to ``benchmarks/results/bench_transform.json``; ``--docs`` replaces the "BoltTransform
overhead" section of ``docs/benchmarks.md`` (other sections are kept).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import torch
from torchrl.data import Unbounded
from torchrl.envs import Transform

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "bench_transform.json"
DOCS = ROOT / "docs" / "benchmarks.md"
SECTION = "## BoltTransform overhead"
LEVEL = "BabyAI-GoToRedBall-v0"
NUM_ENVS = 16
STEPS_PER_BATCH = 64

BOLTS = {
    "go to a box and immediately open it (1 bolt, 2 rules)": [
        {
            "rules": [("F(at_box & X opened_box)", 1.0), ("G(at_box -> X opened_box)", 0.5)],
            "mode": "on_accept",
        }
    ],
    "3 bolts, 6 rules, shaping + violation": [
        {
            "rules": [("F(at_box & X opened_box)", 1.0), ("G(at_box -> X opened_box)", 0.5)],
            "mode": "shaping",
            "violation": -1.0,
            "terminate_on_violation": True,
        },
        {"rules": [("F(at_red_ball & X F at_key)", 1.0), ("G !at_grey_ball", 0.0)], "mode": "progress"},
        {"rules": [("F at_ball", 0.5), ("(!at_key) U at_box", 0.5)], "mode": "terminal"},
    ],
}


class NoopTransform(Transform):
    """torchrl's wrapper cost alone: a transform that changes nothing."""

    def _step(self, tensordict, next_tensordict):
        return next_tensordict

    def _reset(self, tensordict, tensordict_reset):
        return tensordict_reset


class ConstantKeysTransform(NoopTransform):
    """torchrl's cost of carrying the five keys a BoltTransform declares, with nothing computed."""

    def __init__(self, like):
        super().__init__()
        self.like = like  # name -> a tensor shaped like the BoltTransform's output

    def _step(self, tensordict, next_tensordict):
        next_tensordict.pop("fluents")
        for key, value in self.like.items():
            next_tensordict.set(key, value)
        return next_tensordict

    def _reset(self, tensordict, tensordict_reset):
        return self._step(tensordict, tensordict_reset)

    def transform_observation_spec(self, observation_spec):
        del observation_spec["fluents"]
        for key, value in self.like.items():
            observation_spec[key] = Unbounded(shape=value.shape, dtype=value.dtype)
        return observation_spec


def _timed(transform, clock: dict) -> None:
    """Add the CPU time spent in the transform's ``_step`` and ``_reset`` to ``clock['s']``."""
    for name in ("_step", "_reset"):
        inner = getattr(transform, name)

        def timed(tensordict, other, inner=inner):
            start = time.process_time()
            out = inner(tensordict, other)
            clock["s"] += time.process_time() - start
            return out

        setattr(transform, name, timed)


def make_setups(specs) -> tuple[dict, dict, object]:
    from torchrl.envs import TransformedEnv

    from rbplatform import plugins
    from rbplatform.bolts import Bolt, MultiBolt
    from rbplatform.transform import BoltTransform

    bolts = MultiBolt(
        [
            Bolt(s["rules"], fluents="babyai", name=f"b{i}", **{k: v for k, v in s.items() if k != "rules"})
            for i, s in enumerate(specs)
        ]
    )
    make = plugins.load("envs", "babyai")

    def base():
        return make(LEVEL, num_envs=NUM_ENVS, seed=0, fluents=bolts.fluent_factory())

    clock = {"s": 0.0}
    transform = BoltTransform(bolts)
    bolted = TransformedEnv(base(), transform)
    like = {k: v.clone() for k, v in bolted.reset().items() if k in transform.out_keys}
    _timed(transform, clock)
    setups = {
        "env": base(),
        "env + no-op transform": TransformedEnv(base(), NoopTransform()),
        "env + 5 constant keys": TransformedEnv(base(), ConstantKeysTransform(like)),
        "env + BoltTransform": bolted,
    }
    return setups, clock, bolts


def collect_rounds(iterators: dict, rounds: int, batches: int, clock: dict, bolted: tuple[str, ...]):
    """CPU and wall seconds per round of each setup (rounds alternate the setups), and per round the CPU
    share spent inside a timed BoltTransform, for the setups named in ``bolted``."""
    for it in iterators.values():  # warm-up: the first batch allocates the buffers
        next(it)
    cpu: dict[str, list[float]] = {label: [] for label in iterators}
    wall: dict[str, list[float]] = {label: [] for label in iterators}
    inside: dict[str, list[float]] = {label: [] for label in bolted}
    for _ in range(rounds):
        for label, it in iterators.items():
            before = clock["s"]
            start, start_wall = time.process_time(), time.perf_counter()
            for _ in range(batches):
                next(it)
            cpu[label].append(time.process_time() - start)
            wall[label].append(time.perf_counter() - start_wall)
            if label in inside:
                inside[label].append((clock["s"] - before) / cpu[label][-1])
    return cpu, wall, inside


def paired(new: list[float], ref: list[float]) -> float:
    """The median of per-round ratios ``new / ref - 1``."""
    return statistics.median(n / r - 1 for n, r in zip(new, ref, strict=True))


def bench(name: str, specs, rounds: int, batches: int) -> dict:
    from torchrl.collectors import Collector
    from torchrl.envs.utils import RandomPolicy

    setups, clock, bolts = make_setups(specs)
    frames = NUM_ENVS * STEPS_PER_BATCH
    iterators = {
        label: iter(
            Collector(env, RandomPolicy(env.full_action_spec), frames_per_batch=frames, total_frames=-1)
        )
        for label, env in setups.items()
    }
    times, wall, shares = collect_rounds(iterators, rounds, batches, clock, ("env + BoltTransform",))
    inside = shares["env + BoltTransform"]
    med = {label: statistics.median(v) for label, v in times.items()}
    med_wall = {label: statistics.median(v) for label, v in wall.items()}
    plain, noop, const, bolt = (times[k] for k in setups)
    steps = batches * STEPS_PER_BATCH
    return {
        "bolt": name,
        "atoms": list(bolts.atoms),
        "states": [b.num_states for b in bolts],
        "rules": sum(len(b.rules) for b in bolts),
        "cpu_seconds": times,
        "wall_seconds": wall,
        "median_s": med,
        "median_wall_s": med_wall,
        "wall_overhead": med_wall["env + BoltTransform"] / med_wall["env"] - 1,
        "paired_wall_overhead": paired(wall["env + BoltTransform"], wall["env"]),
        "frames_per_round": steps * NUM_ENVS,
        "overhead": med["env + BoltTransform"] / med["env"] - 1,
        "paired_overhead": statistics.median(b / p - 1 for b, p in zip(bolt, plain, strict=True)),
        "wrapper_overhead": med["env + no-op transform"] / med["env"] - 1,
        "over_wrapper": statistics.median(b / n - 1 for b, n in zip(bolt, noop, strict=True)),
        "keys_overhead": med["env + 5 constant keys"] / med["env"] - 1,
        "over_constant_keys": statistics.median(b / c - 1 for b, c in zip(bolt, const, strict=True)),
        "share_inside_transform": statistics.median(inside),
        "batch_step_us": med["env"] / steps * 1e6,
        "transform_us_per_batch_step": statistics.median(inside) * med["env + BoltTransform"] / steps * 1e6,
    }


def training_config(experiment: str):
    """The checked training config of ``experiment`` (``conf/experiment/``), as ``rbp-train`` composes it."""
    from rbplatform.train.config import resolve
    from rbplatform.train.configs import compose

    return resolve(compose([f"experiment={experiment}", "logger.tracking_uri=sqlite://"]))


def bench_policy(rounds: int, batches: int) -> dict:
    """Collection with the training policy (the ``babyai`` agent plugin, sampling as PPO does).

    Four setups, each with its own policy built by the training code for that env's specs:
    ``env``: the env writing the fluents of the ``open_box`` experiment's bolt; ``env + BoltTransform``:
    that env in ``TransformedEnv(env, BoltTransform(bolt))``; ``training env, no bolt`` and ``training env
    + bolt``: ``rbplatform.train.setup.build_setup`` for the ``vanilla`` and ``open_box`` experiments (no
    fluents at all; fluents + object presence + ``Compose(SplitPresence, BoltTransform)``).
    """
    from torchrl.collectors import Collector
    from torchrl.envs import TransformedEnv
    from torchrl.envs.utils import ExplorationType

    from rbplatform import plugins
    from rbplatform.bolts import MultiBolt
    from rbplatform.train.setup import build_agent, build_setup
    from rbplatform.transform import BoltTransform

    vanilla, open_box = training_config("vanilla"), training_config("open_box")
    for cfg in (vanilla, open_box):
        cfg.env.num_envs = NUM_ENVS
    bolted_setup = build_setup(open_box)
    multibolt = MultiBolt(bolted_setup.bolts)
    make = plugins.load("envs", open_box.env.plugin)

    def base():
        return make(open_box.env.id, num_envs=NUM_ENVS, seed=0, fluents=multibolt.fluent_factory())

    clock = {"s": 0.0}
    transform = BoltTransform(multibolt)
    _timed(transform, clock)
    train_bolted = bolted_setup.make_env(seed=0)
    for t in train_bolted.transform.transforms:
        if isinstance(t, BoltTransform):
            _timed(t, clock)
    envs = {
        "env": base(),
        "env + BoltTransform": TransformedEnv(base(), transform),
        "training env, no bolt": build_setup(vanilla).make_env(seed=0),
        "training env + bolt": train_bolted,
    }
    frames = NUM_ENVS * STEPS_PER_BATCH
    iterators = {}
    for label, env in envs.items():
        agent = build_agent(vanilla if label == "training env, no bolt" else open_box, env)
        collector = Collector(
            env,
            agent.policy,
            frames_per_batch=frames,
            total_frames=-1,
            exploration_type=ExplorationType.RANDOM,
            auto_register_policy_transforms=False,
        )
        iterators[label] = iter(collector)
    bolted = ("env + BoltTransform", "training env + bolt")
    cpu, wall, shares = collect_rounds(iterators, rounds, batches, clock, bolted)
    inside = {label: statistics.median(v) for label, v in shares.items()}
    med = {k: statistics.median(v) for k, v in cpu.items()}
    med_wall = {k: statistics.median(v) for k, v in wall.items()}
    steps = batches * STEPS_PER_BATCH
    pairs = {
        "bolt vs env": ("env + BoltTransform", "env"),
        "training bolt vs no bolt": ("training env + bolt", "training env, no bolt"),
    }
    return {
        "bolt": "; ".join(r.formula for b in bolted_setup.bolts for r in b.rules),
        "agent": vars(open_box.agent),
        "cpu_seconds": cpu,
        "wall_seconds": wall,
        "median_s": med,
        "median_wall_s": med_wall,
        "frames_per_round": steps * NUM_ENVS,
        "ratios": {
            name: {
                "cpu": med[a] / med[b] - 1,
                "cpu_paired": paired(cpu[a], cpu[b]),
                "wall": med_wall[a] / med_wall[b] - 1,
                "wall_paired": paired(wall[a], wall[b]),
            }
            for name, (a, b) in pairs.items()
        },
        "share_inside_transform": inside,
        "batch_step_us": med["env"] / steps * 1e6,
    }


def policy_table(r: dict) -> str:
    m, w = r["median_s"], r["median_wall_s"]
    lines = ["| setup | CPU s (median) | wall s (median) |", "|---|---|---|"]
    lines += [f"| {label} | {m[label]:.3f} | {w[label]:.3f} |" for label in m]
    lines += ["", "| comparison | CPU (paired) | wall (paired) |", "|---|---|---|"]
    for name, x in r["ratios"].items():
        lines.append(
            f"| {name} | {x['cpu'] * 100:+.1f}% ({x['cpu_paired'] * 100:+.1f}%) | "
            f"{x['wall'] * 100:+.1f}% ({x['wall_paired'] * 100:+.1f}%) |"
        )
    return "\n".join(lines)


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import tensordict
    import torchrl

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "torchrl": torchrl.__version__,
        "tensordict": tensordict.__version__,
        "platform": platform.platform(),
        "load_average_at_start": list(os.getloadavg()),
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }


def table(rows: list[dict]) -> str:
    lines = [
        "| bolt | env | + no-op transform | + 5 constant keys | + BoltTransform | BoltTransform vs env "
        "(paired) | wall time: vs env (paired) | vs 5 constant keys | time inside BoltTransform |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m = r["median_s"]
        lines.append(
            f"| {r['bolt']} | {m['env']:.3f} s | {m['env + no-op transform']:.3f} s "
            f"({r['wrapper_overhead'] * 100:+.1f}%) | {m['env + 5 constant keys']:.3f} s "
            f"({r['keys_overhead'] * 100:+.1f}%) | {m['env + BoltTransform']:.3f} s | "
            f"{r['overhead'] * 100:+.1f}% ({r['paired_overhead'] * 100:+.1f}%) | "
            f"{r['wall_overhead'] * 100:+.1f}% ({r['paired_wall_overhead'] * 100:+.1f}%) | "
            f"{r['over_constant_keys'] * 100:+.1f}% | {r['share_inside_transform'] * 100:.1f}% "
            f"({r['transform_us_per_batch_step']:.0f} of {r['batch_step_us']:.0f} µs a batch step) |"
        )
    return "\n".join(lines)


BEFORE_AFTER = (
    "What the transform itself costs. Inside a real collection each numpy/torch call of a step costs 2–5 µs "
    "(caches are cold after 16 minigrid steps and the policy), 3× its cost in a tight loop, so the work is "
    "counted in calls. Since the first version of this section the CPU step looks the bolts up jointly (one "
    "table over (joint bolt state, valuation of all atoms, end) holds every output, so any number of bolts "
    "is one index and one gather per output, instead of per-bolt gathers, an onehot sum and the re-lookup "
    "for terminations), skips the termination work when no bolt can stop an episode, and writes the outputs "
    "straight into the tensordict's key table (what `_set_str(validated=True)` does) with one dict update. "
    "Medians of `BoltTransform._step` timed inside a random-policy collection, old vs new code, two "
    "alternating runs each on this machine: 1 bolt 75–81 → 70–72 µs, 3 bolts 118–124 → 85–96 µs; "
    "`_reset` 34–41 → 35–37 µs (tight loop: 1 bolt 45 → 23 µs, 3 bolts 83 → 33 µs, reset 20 → 10 µs). "
    "Most of what remains is one `from_numpy` per output and the index arithmetic (4 `.numpy()`, "
    "2 matmuls, 3 adds); the same run's tables above show that at this size the bolt's own work is "
    "smaller than torchrl's cost of the wrapper and the keys. The whole benchmark run on the old code "
    "(commit 1a3546c, 9 minutes earlier on the same machine, load average 7.3 at its start; "
    "`benchmarks/results/bench_transform_before.json`), against the bare env, CPU (paired): random policy, "
    "1 bolt +19.7% (+21.1%), +5.9% over the constant keys, 83 µs a batch step inside the transform; "
    "3 bolts +27.8% (+28.5%), +14.2%, 127 µs; training policy, BoltTransform vs env +8.2% (+6.5%), wall "
    "+8.8% (+8.9%), 3.2% of the time inside the transform; training with vs without the bolt +19.2% "
    "(+19.9%). Different runs under different load: compare the in-run ratios, not the seconds."
)


def policy_text(r: dict) -> str:
    x, t = r["ratios"]["bolt vs env"], r["ratios"]["training bolt vs no bolt"]
    inside = r["share_inside_transform"]
    return "\n".join(
        [
            "Collection with the policy training uses: the `babyai` agent plugin (FiLM actor-critic, "
            "options from `conf/agent/babyai.yaml`), built by `rbplatform.train.setup.build_agent` for "
            "each env's specs and sampling (`ExplorationType.RANDOM`) as PPO's collector does; same "
            "frames per batch, rounds and alternation. The bolt is the `open_box` experiment's "
            f"({r['bolt']}). "
            "`env`: the env writing that bolt's fluents; `env + BoltTransform`: it in "
            "`TransformedEnv(env, BoltTransform(bolt))`; `training env, no bolt` / `+ bolt`: "
            "`rbplatform.train.setup.build_setup` for the `vanilla` and `open_box` experiments. Note that "
            "without a bolt training does *not* wrap the env in a `TransformedEnv` (it is the bare env, "
            "with no fluent extraction), so the training comparison contains the whole price of a bolt: "
            "fluent extraction, object presence (`count_possible`), `SplitPresence`, the wrapper, the keys, "
            "the transform and the agent's automaton input.",
            "",
            policy_table(r),
            "",
            f"With the training policy the BoltTransform adds {x['cpu'] * 100:+.1f}% CPU time "
            f"({x['cpu_paired'] * 100:+.1f}% paired) and {x['wall'] * 100:+.1f}% wall time "
            f"({x['wall_paired'] * 100:+.1f}% paired) to collection at batch {NUM_ENVS} "
            f"({'met' if x['cpu_paired'] <= 0.03 else 'not met'} on CPU time, paired), of which "
            f"{inside['env + BoltTransform'] * 100:.1f}% of the collection's CPU time is spent inside "
            "`BoltTransform._step`/`_reset` (the rest is torchrl's wrapper and keys, as above, and the agent "
            "reading the automaton one-hot). Wall time on this loaded machine (other engineers' jobs on "
            "two cores) is noisier than CPU time; read the paired ratios. A bolt as training runs it costs "
            f"{t['cpu'] * 100:+.1f}% CPU ({t['cpu_paired'] * 100:+.1f}% paired), "
            f"{t['wall'] * 100:+.1f}% wall ({t['wall_paired'] * 100:+.1f}% paired) over training without "
            f"one; the transform's own share there is {inside['training env + bolt'] * 100:.1f}%.",
        ]
    )


def write_docs(results: dict, markdown: str, command: str) -> None:
    m = results["machine"]
    rows = results["rows"]
    target = " ".join(
        f"{r['bolt']}: {r['overhead'] * 100:+.1f}% ({'met' if r['overhead'] <= 0.03 else 'not met'});"
        for r in rows
    )
    section = "\n".join(
        [
            SECTION,
            "",
            f"Command: `{command}` ({m['date']}).",
            "",
            f"Machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, torch {m['torch']}, "
            f"torchrl {m['torchrl']}, tensordict {m['tensordict']}. Load average at the start: "
            f"{', '.join(f'{x:.1f}' for x in m['load_average_at_start'])}.",
            "",
            f"Collection of `{LEVEL}` with rbp-babyai's batched env of {NUM_ENVS} sub-environments, the "
            "BabyAI fluent extractor of the bolts' atoms and a random policy, through torchrl's `Collector` "
            f"(frames_per_batch = {NUM_ENVS} × {STEPS_PER_BATCH}). Four setups, identical but for what "
            "wraps the env: none; `TransformedEnv` with a transform that does nothing (torchrl's wrapper); "
            "one that only removes `fluents` and writes five constant tensors shaped like the bolt's outputs "
            "(torchrl's cost of carrying those keys through steps, resets, `step_mdp` and the collector's "
            "buffers); and `BoltTransform`. Each round collects "
            f"{results['batches']} batches ({rows[0]['frames_per_round']} frames) with each setup in turn; "
            f"{results['rounds']} rounds; times are CPU seconds of this single-threaded process "
            "(`time.process_time`), which keeps other processes' load out of the numbers better than wall "
            'time (`time.perf_counter`, also given), and are medians over the rounds ("paired": the '
            "median of per-round ratios). The last column is the share of collection CPU time spent inside "
            "`BoltTransform._step`/`_reset` themselves. "
            "Fluent extraction costs the same in every setup and is not counted. Other developers' processes "
            "share the two cores, so the run-to-run spread of the ratios is several points; read the ratios "
            "from the same run. Raw numbers: `benchmarks/results/bench_transform.json`.",
            "",
            "### Random policy",
            "",
            markdown,
            "",
            f"Against the bare env (the issue's target, at most 3% at batch {NUM_ENVS}): {target} torchrl's "
            "part — its `TransformedEnv` wrapper and carrying five more keys — is "
            + ", ".join(f"{r['keys_overhead'] * 100:+.1f}%" for r in rows)
            + "; the bolt's own work adds "
            + ", ".join(f"{r['over_constant_keys'] * 100:+.1f}%" for r in rows)
            + " over the constant keys ("
            + ", ".join(f"{r['transform_us_per_batch_step']:.0f} µs" for r in rows)
            + " a batch step inside the transform, resets included). A random policy costs nothing, so this "
            "is the transform's cost against the env alone.",
            "",
            "### Training policy",
            "",
            policy_text(results["policy"]),
            "",
            BEFORE_AFTER,
            "",
            "",
        ]
    )
    text = DOCS.read_text() if DOCS.exists() else "# Benchmarks\n\n"
    if SECTION in text:
        start = text.index(SECTION)
        nxt = text.find("\n## ", start + len(SECTION))
        text = text[:start] + section + (text[nxt + 1 :] if nxt >= 0 else "")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    DOCS.write_text(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--batches", type=int, default=2, help="batches per round and setup")
    parser.add_argument("--docs", action="store_true", help="update docs/benchmarks.md")
    parser.add_argument("--policy-only", action="store_true", help="only the training-policy setups")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results = {"machine": machine(), "rounds": args.rounds, "batches": args.batches, "rows": []}
    if not args.policy_only:
        for name, specs in BOLTS.items():
            results["rows"].append(bench(name, specs, args.rounds, args.batches))
            print(table(results["rows"][-1:]), flush=True)
    results["policy"] = bench_policy(args.rounds, args.batches)
    print(policy_table(results["policy"]), flush=True)
    markdown = table(results["rows"])
    print(markdown)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1))
    if args.docs:
        command = " ".join([".venv/bin/python", "benchmarks/bench_transform.py", *sys.argv[1:]])
        write_docs(results, markdown, command)


if __name__ == "__main__":
    main()
