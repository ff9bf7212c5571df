"""Recovery of restraining bolts learned from traces: how often the learned DFA is the true bolt.

    nice -n 10 .venv/bin/python benchmarks/bench_learn.py [--targets 48] [--sat-targets 8]
    .venv/bin/python benchmarks/bench_learn.py --quick       # a check (6 targets, nothing written)
    .venv/bin/python benchmarks/bench_learn.py --cli-only    # time rbp learn-bolt again, into the results

Targets: random bolts of 2 to 8 states over 2 to 4 fluents — formulas drawn from a family of LTLf patterns
(eventually, sequences, strict and immediate successions, unordered pairs, reach-avoid, safety, response,
precedence) over randomly chosen fluents, compiled by ``rbplatform.logic.compile_dfa``, kept when the
minimal DFA has at most 8 states. Each target gets a *domain* in turn: none, ``exclusive`` (at most one
fluent at a time, like locations) or ``monotone`` (a fluent once true stays true and at most one becomes
true per step, like Breakout's columns).

Traces are random walks the domain allows (a walk is *guided* with probability 1/2: then each step takes,
half of the time, a letter that brings the target closer to acceptance). Three settings:

* ``labelled``: walks of 1 to 12 steps, labelled by the target;
* ``goals``: the same for co-safety targets only, learned with ``prefix_closed_negatives`` (what a user who
  knows the bolt is a goal would give: ``--prefix-closed-negatives``); no ``sat`` (to bound the run);
* ``expert``: goals only (co-safety targets): guided walks that stop as soon as the target accepts (an
  expert that stops when done), all positive; learned with ``goal_at_end`` and the domain.

Each algorithm learns from 30, 100, 300, 500 and 1,000 traces; a learned DFA is *recovered* when it is
language-equivalent to the target within the domain (``shortest_difference(learned, target, domain) is
None``). ``sat`` runs in a child process stopped after ``--sat-timeout`` seconds (a timeout is a failure).
``lstar`` (the target as oracle) is a reference: it always recovers, its cost is queries. It also times
``rbp learn-bolt`` (the command, start-up included) on 1,000 traces of up to 50 steps.

Writes ``benchmarks/results/bench_learn.json`` and prints a markdown table and the failures from 500 traces
up, each with the shortest trace telling the learned bolt from the target, in English.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import random
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from itertools import combinations
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "bench_learn.json"
FLUENTS = ("a", "b", "c", "d")
SIZES = (30, 100, 300, 500, 1000)
PASSIVE = ("rpni", "edsm", "sat")
MAX_STATES = 8

# pattern -> (formula template over p0, p1, p2, co-safety: a goal an expert can reach and stop)
PATTERNS = {
    "eventually": ("F p0", True),
    "sequence": ("F(p0 & F p1)", True),
    "sequence3": ("F(p0 & F(p1 & F p2))", True),
    "strict_sequence": ("F(p0 & X F p1)", True),
    "immediately": ("F(p0 & X p1)", True),
    "both": ("F p0 & F p1", True),
    "reach_avoid": ("!p1 U p0", True),
    "avoid_then_sequence": ("!p2 U (p0 & F p1)", True),
    "sequence_and_other": ("F(p0 & F p1) & F p2", True),
    "safety": ("G !p0", False),
    "response": ("G(p0 -> F p1)", False),
    "precedence": ("G !p1 | (!p1 U p0)", False),
    "no_return": ("G(p0 -> X G !p1)", False),
}


# --------------------------------------------------------------------------------------- targets


def domain_formula(kind: str, atoms: tuple[str, ...]) -> str | None:
    pairs = list(combinations(atoms, 2))
    if kind == "none":
        return None
    if kind == "exclusive":
        return "G(" + " & ".join(f"!({x} & {y})" for x, y in pairs) + ")"
    keep = " & ".join(f"({x} -> WX {x})" for x in atoms)
    one_new = " & ".join(f"((!{x} & !{y}) -> WX !({x} & {y}))" for x, y in pairs)
    first = " & ".join(f"!({x} & {y})" for x, y in pairs)
    return f"G({keep} & {one_new}) & {first}"


def random_targets(n: int, rng: random.Random, goals_only: bool = False) -> list[dict]:
    from rbplatform.logic import compile_dfa

    kinds = ("none", "exclusive", "monotone")
    names = [p for p, (_, goal) in PATTERNS.items() if goal or not goals_only]
    out: list[dict] = []
    while len(out) < n:
        k = rng.choice((2, 3, 4))
        atoms = FLUENTS[:k]
        pattern = rng.choice(names)
        template = PATTERNS[pattern][0]
        needed = 3 if "p2" in template else 2 if "p1" in template else 1
        if needed > k:
            continue
        chosen = rng.sample(atoms, needed)
        formula = template
        for i, atom in enumerate(chosen):
            formula = formula.replace(f"p{i}", atom)
        dfa = compile_dfa(formula, atoms=list(atoms))
        if not 2 <= dfa.num_states <= MAX_STATES:
            continue
        kind = kinds[len(out) % len(kinds)]
        out.append(
            {
                "formula": formula,
                "pattern": pattern,
                "atoms": atoms,
                "states": dfa.num_states,
                "domain": domain_formula(kind, atoms),
                "domain_kind": kind,
            }
        )
    return out


# ---------------------------------------------------------------------------------------- traces


class Walker:
    """Random walks within a domain, optionally guided towards the target's acceptance."""

    def __init__(self, target, domain, rng: random.Random):
        self.target, self.domain, self.rng = target, domain, rng
        width = 1 << len(target.atoms)
        self.distance = target.distance.tolist()
        if domain is None:
            self.allowed = None
            self.all_letters = list(range(width))
        else:
            dead = set(domain.dead)
            self.allowed = {
                q: [v for v in range(width) if domain.next_state(q, v) not in dead]
                for q in range(domain.num_states)
            }

    def walk(self, length: int, guided: bool, stop_at_goal: bool = False) -> list[int] | None:
        t = self.target.initial
        d = self.domain.initial if self.domain is not None else 0
        word: list[int] = []
        for _ in range(length):
            letters = self.all_letters if self.allowed is None else self.allowed[d]
            if not letters:
                break
            if guided and self.rng.random() < 0.5:
                closer = [
                    v for v in letters if self.distance[self.target.next_state(t, v)] < self.distance[t]
                ]
                letters = closer or letters
            v = self.rng.choice(letters)
            word.append(v)
            t = self.target.next_state(t, v)
            if self.domain is not None:
                d = self.domain.next_state(d, v)
            if stop_at_goal and t in self.target.accepting:
                return word
        return None if stop_at_goal else word


def labelled_traces(walker: Walker, n: int, max_length: int = 12) -> list[tuple[list[int], bool]]:
    rng = walker.rng
    out = []
    for _ in range(n):
        word = walker.walk(rng.randint(1, max_length), guided=rng.random() < 0.5)
        out.append((word, walker.target.accepts(word)))
    return out


def expert_traces(walker: Walker, n: int, max_length: int = 30) -> list[tuple[list[int], bool]]:
    out = []
    for _ in range(50 * n):
        word = walker.walk(max_length, guided=True, stop_at_goal=True)
        if word is not None:
            out.append((word, True))
            if len(out) == n:
                break
    return out


def to_traces(pairs, atoms):
    from rbplatform.learning import LabelledTrace, decode

    return [
        LabelledTrace(tuple(frozenset(s) for s in decode(tuple(w), atoms)), label, f"trace {i}")
        for i, (w, label) in enumerate(pairs)
    ]


# -------------------------------------------------------------------------------------- learning


def learn_once(algorithm: str, target_info: dict, pairs, setting: str, options: dict | None = None) -> dict:
    """One learning and its check: recovered, seconds, states, the difference in English if any."""
    from rbplatform.learning import learn, prepare
    from rbplatform.logic import compile_dfa, shortest_difference
    from rbplatform.logic.render import plain_words

    atoms = target_info["atoms"]
    target = compile_dfa(target_info["formula"], atoms=list(atoms))
    domain = compile_dfa(target_info["domain"], atoms=list(atoms)) if target_info["domain"] else None
    try:
        sample = prepare(
            to_traces(pairs, atoms),
            atoms,
            domain,
            goal_at_end=setting == "expert",
            prefix_closed_negatives=setting == "goals",
            both_labels=algorithm != "lstar",
        )
        learned = learn(algorithm, sample, domain, options)
    except Exception as exc:  # a sample with one label only, a learner that fails: not recovered
        return {"recovered": False, "seconds": None, "error": str(exc).splitlines()[0][:200]}
    trace = shortest_difference(learned.dfa, target, domain)
    record = {"recovered": trace is None, "seconds": learned.seconds, "states": learned.dfa.num_states}
    if learned.provenance.get("learner"):
        record["queries"] = learned.provenance["learner"]
    if trace is not None:
        from rbplatform.learning import describe_trace

        who = "the learned bolt" if learned.dfa.accepts(trace) else "the target"
        record["difference"] = f"{who} accepts: {describe_trace(trace, plain_words)}"
    return record


def _child(conn, args) -> None:
    conn.send(learn_once(*args))
    conn.close()


def learn_with_timeout(args: tuple, timeout: float) -> dict:
    """``learn_once`` in a child process, stopped after ``timeout`` seconds."""
    parent, child = multiprocessing.Pipe(duplex=False)
    proc = multiprocessing.get_context("fork").Process(target=_child, args=(child, args))
    start = time.perf_counter()
    proc.start()
    ready = parent.poll(timeout)
    if not ready:
        proc.kill()
        proc.join()
        return {"recovered": False, "seconds": None, "error": f"timed out after {timeout:g} s"}
    record = parent.recv()
    proc.join()
    record["wall"] = time.perf_counter() - start
    return record


# ----------------------------------------------------------------------------------------- study


def study(args: argparse.Namespace) -> dict:
    from rbplatform.logic import compile_dfa

    rng = random.Random(args.seed)
    settings = {
        "labelled": random_targets(args.targets, rng),
        "expert": random_targets(args.targets, rng, goals_only=True),
        "goals": random_targets(args.targets, rng, goals_only=True),
    }
    cells: dict[str, dict] = {}
    failures: list[dict] = []
    for setting, targets in settings.items():
        for index, info in enumerate(targets):
            atoms = info["atoms"]
            target = compile_dfa(info["formula"], atoms=list(atoms))
            domain = compile_dfa(info["domain"], atoms=list(atoms)) if info["domain"] else None
            walker = Walker(target, domain, random.Random(args.seed * 1000 + index))
            make = expert_traces if setting == "expert" else labelled_traces
            pool = make(walker, max(SIZES))
            for n in SIZES:
                pairs = pool[:n]
                for algorithm in PASSIVE:
                    too_big = index >= args.sat_targets or n > args.sat_max_traces or setting == "goals"
                    if algorithm == "sat" and too_big:
                        continue
                    job = (algorithm, info, pairs, setting)
                    record = (
                        learn_with_timeout(job, args.sat_timeout) if algorithm == "sat" else learn_once(*job)
                    )
                    key = f"{setting}/{algorithm}/{n}"
                    cells.setdefault(key, {"runs": []})["runs"].append(record)
                    if not record["recovered"] and sum(f["cell"] == key for f in failures) < 12:
                        failures.append({"cell": key, "target": info, **record})
            if setting == "labelled":
                record = learn_once("lstar", info, pool[:30], setting, {"oracle": target})
                cells.setdefault("labelled/lstar/oracle", {"runs": []})["runs"].append(record)
            print(
                f"{setting} {index + 1}/{len(targets)}: {info['formula']} ({info['domain_kind']})", flush=True
            )
    for cell in cells.values():
        runs = cell["runs"]
        times = [r["seconds"] for r in runs if r["seconds"] is not None]
        cell.update(
            recovered=sum(r["recovered"] for r in runs),
            total=len(runs),
            timeouts=sum("timed out" in r.get("error", "") for r in runs),
            median_seconds=statistics.median(times) if times else None,
            max_seconds=max(times) if times else None,
        )
    return {"settings": {k: v for k, v in settings.items()}, "cells": cells, "failures": failures}


def time_cli(seed: int, cli_timeout: float) -> dict:
    """``rbp learn-bolt`` end to end on 1,000 labelled traces of up to 50 steps over 4 fluents: rpni three
    times, edsm (pure Python, much slower on long traces) once, stopped after ``cli_timeout`` seconds."""
    from rbplatform.learning import decode, trace_line
    from rbplatform.logic import compile_dfa

    rng = random.Random(seed)
    formula = "!d U (a & F(b & F c))"  # 5 states; about 3 in 4 random walks accept it
    target = compile_dfa(formula, atoms=list(FLUENTS))
    walker = Walker(target, None, rng)
    pairs = labelled_traces(walker, 1000, max_length=50)
    out: dict = {"target": formula, "target_states": target.num_states, "traces": 1000, "max_length": 50}
    out["accepted"] = sum(label for _, label in pairs)
    out["runs"] = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "traces.jsonl"
        path.write_text("".join(trace_line(decode(tuple(w), FLUENTS), label) + "\n" for w, label in pairs))
        rbp = str(Path(sys.executable).with_name("rbp"))
        for algorithm, rounds in (("rpni", 3), ("edsm", 1)):
            walls, record = [], {}
            cpus = []
            for _ in range(rounds):
                start = time.perf_counter()
                used = resource.getrusage(resource.RUSAGE_CHILDREN)
                try:
                    done = subprocess.run(
                        [rbp, "learn-bolt", str(path), "--algorithm", algorithm, "--compare", formula],
                        capture_output=True,
                        text=True,
                        timeout=cli_timeout,
                    )
                except subprocess.TimeoutExpired:
                    record = {"error": f"timed out after {cli_timeout:g} s"}
                    break
                walls.append(time.perf_counter() - start)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpus.append(after.ru_utime + after.ru_stime - used.ru_utime - used.ru_stime)
                record = json.loads(done.stdout)
            out["runs"][algorithm] = {
                "equivalent": record.get("comparison", {}).get("equivalent"),
                "wall_seconds": walls,
                "cpu_seconds": cpus,
                "learn_seconds": record.get("learn_seconds"),
                "states": record.get("num_states"),
                "error": record.get("error"),
            }
    return out


def table(cells: dict) -> str:
    lines = ["| setting | algorithm | " + " | ".join(f"{n} traces" for n in SIZES) + " |"]
    lines.append("|---|---|" + "---|" * len(SIZES))
    for setting in ("labelled", "goals", "expert"):
        for algorithm in PASSIVE:
            row = []
            for n in SIZES:
                cell = cells.get(f"{setting}/{algorithm}/{n}")
                if cell is None:
                    row.append("—")
                    continue
                pct = 100 * cell["recovered"] / cell["total"]
                ms = cell["median_seconds"]
                extra = f", {cell['timeouts']} timed out" if cell["timeouts"] else ""
                when = f"{1000 * ms:.0f} ms" if ms is not None and ms < 1 else f"{ms:.1f} s" if ms else "—"
                row.append(f"{pct:.0f} % of {cell['total']} ({when}{extra})")
            lines.append(f"| {setting} | {algorithm} | " + " | ".join(row) + " |")
    lstar = cells.get("labelled/lstar/oracle")
    if lstar:
        queries = [r["queries"]["membership_queries"] for r in lstar["runs"] if "queries" in r]
        lines.append(
            "\nlstar (the target as oracle, within the domain): "
            f"{lstar['recovered']}/{lstar['total']} recovered, "
            f"median {statistics.median(queries):.0f} membership queries, "
            f"median {1000 * lstar['median_seconds']:.0f} ms"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", type=int, default=48, help="random targets per setting")
    parser.add_argument("--sat-targets", type=int, default=8, help="of which sat learns the first N")
    parser.add_argument("--sat-max-traces", type=int, default=100, help="sat learns from at most this many")
    parser.add_argument("--sat-timeout", type=float, default=10.0)
    parser.add_argument("--cli-timeout", type=float, default=60.0, help="edsm's rbp learn-bolt stops here")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--quick", action="store_true", help="6 targets, sat on 2, edsm's command stopped at 10 s (a check)"
    )
    parser.add_argument(
        "--cli-only", action="store_true", help="time rbp learn-bolt again, into the saved results' cli"
    )
    args = parser.parse_args()
    if args.quick:
        args.targets, args.sat_targets, args.cli_timeout = 6, 2, 10.0
    start = time.perf_counter()
    results = json.loads(RESULTS.read_text()) if args.cli_only else study(args)
    results["cli"] = time_cli(args.seed, args.cli_timeout)
    results["cli"]["load_average"] = os.getloadavg()
    results["machine"] = {"python": platform.python_version(), "cpus": multiprocessing.cpu_count()}
    if not args.cli_only:
        results["args"] = vars(args)
        results["seconds"] = time.perf_counter() - start
    if not args.quick:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        RESULTS.write_text(json.dumps(results, indent=1, default=list) + "\n")
    print(table(results["cells"]))
    print("\nrbp learn-bolt on 1,000 traces of up to 50 steps (wall seconds, start-up included):")
    for algorithm, run in results["cli"]["runs"].items():
        walls = ", ".join(f"{w:.2f}" for w in run["wall_seconds"]) or run["error"]
        cpu = ", ".join(f"{c:.2f}" for c in run.get("cpu_seconds", []))
        print(
            f"  {algorithm}: {walls} (CPU {cpu}; learning {run['learn_seconds']} s, {run['states']} states, "
            f"equivalent: {run['equivalent']})"
        )
    print("\nfailures from 500 traces or more (the shortest trace telling the learned bolt from the target):")
    large = [f for f in results["failures"] if int(f["cell"].rsplit("/", 1)[1]) >= 500]
    for failure in large[:12]:
        t = failure["target"]
        why = failure.get("difference") or failure.get("error")
        print(f"  {failure['cell']}: {t['formula']} within {t['domain_kind']}: {why}")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
