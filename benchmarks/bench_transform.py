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

Rounds alternate the setups so that load from other processes hits them alike; times are CPU seconds of
this single-threaded process, medians over the rounds, and ratios also as medians of per-round ratios.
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
    for it in iterators.values():  # warm-up: the first batch allocates the buffers
        next(it)
    times: dict[str, list[float]] = {label: [] for label in setups}
    inside: list[float] = []
    for _ in range(rounds):
        for label, it in iterators.items():
            before = clock["s"]
            start = time.process_time()
            for _ in range(batches):
                next(it)
            times[label].append(time.process_time() - start)
            if label == "env + BoltTransform":
                inside.append((clock["s"] - before) / times[label][-1])
    med = {label: statistics.median(v) for label, v in times.items()}
    plain, noop, const, bolt = (times[k] for k in setups)
    steps = batches * STEPS_PER_BATCH
    return {
        "bolt": name,
        "atoms": list(bolts.atoms),
        "states": [b.num_states for b in bolts],
        "rules": sum(len(b.rules) for b in bolts),
        "cpu_seconds": times,
        "median_s": med,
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
        "(paired) | vs 5 constant keys | time inside BoltTransform |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m = r["median_s"]
        lines.append(
            f"| {r['bolt']} | {m['env']:.3f} s | {m['env + no-op transform']:.3f} s "
            f"({r['wrapper_overhead'] * 100:+.1f}%) | {m['env + 5 constant keys']:.3f} s "
            f"({r['keys_overhead'] * 100:+.1f}%) | {m['env + BoltTransform']:.3f} s | "
            f"{r['overhead'] * 100:+.1f}% ({r['paired_overhead'] * 100:+.1f}%) | "
            f"{r['over_constant_keys'] * 100:+.1f}% | {r['share_inside_transform'] * 100:.1f}% "
            f"({r['transform_us_per_batch_step']:.0f} of {r['batch_step_us']:.0f} µs a batch step) |"
        )
    return "\n".join(lines)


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
            'time, and are medians over the rounds ("paired": the median of per-round ratios). The last '
            "column is the share of collection time spent inside `BoltTransform._step`/`_reset` themselves. "
            "Fluent extraction costs the same in every setup and is not counted. Other developers' processes "
            "share the two cores, so the run-to-run spread of the ratios is several points; read the ratios "
            "from the same run. Raw numbers: `benchmarks/results/bench_transform.json`.",
            "",
            markdown,
            "",
            f"Target (the transform adds at most 3% at batch 16): {target} measured against the bare env, "
            "the target is not met on this machine. The difference splits into torchrl's part — its "
            "`TransformedEnv` wrapper and carrying five more keys ("
            + ", ".join(f"{r['keys_overhead'] * 100:+.1f}%" for r in rows)
            + ") — and the bolt's own work ("
            + ", ".join(f"{r['over_constant_keys'] * 100:+.1f}%" for r in rows)
            + " over the constant keys; "
            + ", ".join(f"{r['transform_us_per_batch_step']:.0f} µs" for r in rows)
            + " a batch step inside the transform). That work is one gather per output on tabulated bolt "
            "steps plus reading and writing the keys; inside a collection each of its ~35 numpy/torch/"
            "tensordict calls costs a few µs (cold caches after 16 minigrid steps, collector-wide garbage "
            "collection), several times its cost in a tight loop. In training the env is a "
            "`TransformedEnv` anyway (`rbplatform/train/setup.py`), so the wrapper is paid there with or "
            "without a bolt.",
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
    args = parser.parse_args()
    torch.set_num_threads(1)
    results = {"machine": machine(), "rounds": args.rounds, "batches": args.batches, "rows": []}
    for name, specs in BOLTS.items():
        results["rows"].append(bench(name, specs, args.rounds, args.batches))
        print(table(results["rows"][-1:]), flush=True)
    markdown = table(results["rows"])
    print(markdown)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1))
    if args.docs:
        command = " ".join([".venv/bin/python", "benchmarks/bench_transform.py", *sys.argv[1:]])
        write_docs(results, markdown, command)


if __name__ == "__main__":
    main()
