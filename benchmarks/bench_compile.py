"""LTLf -> minimal DFA: rbplatform's compiler against MONA and ltlf2dfa, side by side, per formula family.

    .venv/bin/python benchmarks/bench_compile.py [--repeats 3] [--quick] [--docs]

For each family and n it times, on the same machine (ours and MONA round-robin: each round runs every
cell once with ours, and in ``--repeats`` of the rounds once with MONA, so that both see the same load):

* ``ours``: ``rbplatform.logic.compile_dfa(text)`` (parsing included), in a fresh worker process per
  repeat so that no cache survives from one repeat to the next;
* ``mona``: the ``mona -q -u -w`` process alone on ltlf2dfa's MONA program (start-up included,
  writing the program is not);
* ``ltlf2dfa``: ``ltlf2dfa``'s parse + ``to_dfa()`` end to end (MONA plus its output parsing and sympy
  guard simplification), in a subprocess that imports a private copy of the package, because
  ``to_dfa()`` writes into its own package folder. It gives up after its hard-coded 30 s.

It prints a markdown table of medians and the ratios MONA/ours and ltlf2dfa/ours, writes every raw
time to ``benchmarks/results/bench_compile.json``, and with ``--docs`` replaces the "Logic compiler"
section of ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.logic import formula_gen as gen  # noqa: E402
from tests.logic.reference import MONA, MonaTimeout, mona_program, run_mona  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "bench_compile.json"
DOCS = ROOT / "docs" / "benchmarks.md"
SECTION = "## Logic compiler"
RANDOM = "random formulas"
QUICK_SIZES = {"random formulas": (4, 8)}
EXTRA_OURS = 4
SKIPPED = "skipped (timed out at a smaller n)"


# ---------------------------------------------------------------------------------------------------
# Workers (run as `bench_compile.py --worker ours|ltlf2dfa`, formulas as JSON on standard input)


class _Timeout(Exception):
    pass


def _alarm(_signum, _frame):
    raise _Timeout


def _worker_ours(cells: list[dict], skip: list[int], timeout: float) -> list[dict]:
    import gc

    import torch

    torch.set_num_threads(1)
    from rbplatform.logic import compile_dfa

    compile_dfa("warm_up U (up & X warm_up)")  # one-time start-up (grammar tables), not per formula
    signal.signal(signal.SIGALRM, _alarm)
    results: list[dict] = []
    timed_out: set[str] = set()
    for index, cell in enumerate(cells):
        if index in skip or cell["family"] in timed_out:
            results.append({"error": SKIPPED})
            continue
        seconds, states = [], []
        try:
            for text in cell["texts"]:
                dfa = None  # free the previous automaton outside the timed region
                gc.collect()
                signal.setitimer(signal.ITIMER_REAL, timeout)
                start = time.perf_counter()
                dfa = compile_dfa(text)
                seconds.append(time.perf_counter() - start)
                signal.setitimer(signal.ITIMER_REAL, 0)
                states.append(int(dfa.num_states))
            results.append({"seconds": sum(seconds), "states": states})
        except _Timeout:
            timed_out.add(cell["family"])
            results.append({"error": f"timeout ({timeout:g} s)", "limit_s": timeout})
        except Exception as exc:
            signal.setitimer(signal.ITIMER_REAL, 0)
            results.append({"error": f"{type(exc).__name__}: {exc}"[:200]})
    return results


def _worker_ltlf2dfa(texts: list[str], repeats: int) -> dict:
    from ltlf2dfa.parser.ltlf import LTLfParser

    parser = LTLfParser()
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        for text in texts:
            dot = parser(text).to_dfa()
            if not isinstance(dot, str) or "digraph" not in dot:
                return {"error": "no DFA"}
        runs.append(time.perf_counter() - start)
        if runs[-1] > 2.0:
            break
    return {"runs": runs}


def _worker_main(kind: str) -> None:
    job = json.load(sys.stdin)
    if kind == "ours":
        out = _worker_ours(job["cells"], job["skip"], job["timeout"])
    else:
        try:
            out = _worker_ltlf2dfa(job["texts"], job["repeats"])
        except TypeError:  # to_dfa() gets False from its MONA call after its own 30 s timeout
            out = {"error": "timeout (ltlf2dfa's 30 s)", "limit_s": 30.0}
    json.dump(out, sys.stdout)


# ---------------------------------------------------------------------------------------------------
# The three contenders


def ours_round(jobs: list[dict], results: list[dict], timeout: float) -> None:
    """One run of every cell in one fresh worker process; appends to ``results`` (or records the error)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    skip = [i for i, r in enumerate(results) if "error" in r]
    job = json.dumps({"cells": jobs, "skip": skip, "timeout": timeout})
    done = subprocess.run(
        [sys.executable, __file__, "--worker", "ours"],
        input=job,
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"the compiler's worker failed:\n{done.stderr[-3000:]}")
    for result, out in zip(results, json.loads(done.stdout), strict=True):
        if "error" in out:
            if "error" not in result:
                result.update({k: v for k, v in out.items()})
        else:
            result["runs"].append(out["seconds"])
            result["states"] = out["states"]


def mona_once(programs: list[str], result: dict, timeout: float) -> bool:
    """One MONA run over a cell's programs (times summed) appended to ``result``; False on a timeout."""
    try:
        result["runs"].append(sum(run_mona(program, timeout=timeout)[1] for program in programs))
    except MonaTimeout:
        result.update({"error": f"timeout ({timeout:g} s)", "limit_s": timeout})
        return False
    return True


def time_ltlf2dfa(texts: list[str], repeats: int, package_copy: Path, timeout: float) -> dict:
    env = {**os.environ, "PYTHONPATH": str(package_copy)}
    try:
        done = subprocess.run(
            [sys.executable, __file__, "--worker", "ltlf2dfa"],
            input=json.dumps({"texts": texts, "repeats": repeats}),
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return {"runs": [], "error": f"timeout ({timeout:g} s)", "limit_s": timeout}
    if done.returncode != 0:
        return {"runs": [], "error": (done.stderr.strip().splitlines() or ["failed"])[-1][:200]}
    return {"runs": [], **json.loads(done.stdout)}


def _copy_ltlf2dfa(into: Path) -> Path:
    import ltlf2dfa

    shutil.copytree(
        Path(ltlf2dfa.__file__).parent, into / "ltlf2dfa", ignore=shutil.ignore_patterns("*.mona")
    )
    return into


# ---------------------------------------------------------------------------------------------------
# Cells, the run, the report


def cells_to_run(quick: bool) -> list[dict]:
    cells = []
    for family in gen.FAMILIES:
        for n in family.test_sizes[:3] if quick else family.sizes:
            tree = family.build(n)
            cells.append(
                {"family": family.name, "n": n, "linear": family.linear, "trees": [tree], "formulas": 1}
            )
    for n in QUICK_SIZES[RANDOM] if quick else (4, 8, 16, 32, 64):
        trees = gen.random_of_size(n)
        cells.append({"family": RANDOM, "n": n, "linear": False, "trees": trees, "formulas": len(trees)})
    return cells


def median(runs: list[float]) -> float | None:
    return statistics.median(runs) if runs else None


def run(args) -> dict:
    """Ours and MONA round-robin (a round: every cell once with each), then ltlf2dfa per cell."""
    load_at_start = os.getloadavg()
    cells = cells_to_run(args.quick)
    jobs = [{"family": c["family"], "texts": [gen.to_ours(t) for t in c["trees"]]} for c in cells]
    programs = [[mona_program(gen.to_ltlf2dfa(t)) for t in c["trees"]] for c in cells]
    ours: list[dict] = [{"runs": []} for _ in cells]
    mona: list[dict] = [{"runs": []} for _ in cells]
    rounds = args.repeats + EXTRA_OURS  # ours is cheap: more repeats
    # MONA's repeats spread over the rounds (the first and the last included)
    mona_rounds = {round(i * (rounds - 1) / max(1, args.repeats - 1)) for i in range(args.repeats)}
    mona_gave_up: set[str] = set()
    for r in range(rounds):
        ours_round(jobs, ours, args.timeout)
        if r not in mona_rounds:
            continue
        for cell, result, progs in zip(cells, mona, programs, strict=True):
            if "error" in result or (result["runs"] and result["runs"][-1] > 5.0):
                continue  # failed, or slow enough that one run is enough
            if cell["family"] in mona_gave_up:
                result["error"] = SKIPPED
            elif not mona_once(progs, result, args.timeout):
                mona_gave_up.add(cell["family"])
        print(f"round {r + 1}/{rounds} done, load {os.getloadavg()[0]:.1f}", file=sys.stderr, flush=True)
    given_up: set[str] = set()
    with tempfile.TemporaryDirectory(prefix="rbp-bench-ltlf2dfa-") as tmp:
        package_copy = _copy_ltlf2dfa(Path(tmp))
        for cell, mine, theirs in zip(cells, ours, mona, strict=True):
            cell["ours"], cell["mona"] = mine, theirs
            if cell["family"] in given_up:
                cell["ltlf2dfa"] = {"runs": [], "error": SKIPPED}
            else:
                texts = [gen.to_ltlf2dfa(t) for t in cell["trees"]]
                cell["ltlf2dfa"] = time_ltlf2dfa(texts, args.repeats, package_copy, args.timeout)
                if cell["ltlf2dfa"].get("error", "").startswith("timeout"):
                    given_up.add(cell["family"])
            print(_row(cell), file=sys.stderr, flush=True)
    for cell in cells:
        cell["formula"] = gen.to_ours(cell["trees"][0]) if cell["formulas"] == 1 else None
        del cell["trees"]
    facts = machine_facts() | {"load_average_at_start": load_at_start, "load_average_at_end": os.getloadavg()}
    return {"machine": facts, "repeats": args.repeats, "timeout_s": args.timeout, "cells": cells}


def machine_facts() -> dict:
    cpu = "unknown"
    with open("/proc/cpuinfo", encoding="utf-8") as info:
        for line in info:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mona_version = subprocess.run([MONA], capture_output=True, text=True, check=False).stdout.splitlines()
    from importlib.metadata import version

    git = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    )

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "mona": mona_version[0] if mona_version else "?",
        "ltlf2dfa": version("ltlf2dfa"),
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
        "commit": os.environ.get("RBP_BENCH_COMMIT") or git.stdout.strip() or "?",
    }


def _ms(result: dict) -> str:
    value = median(result.get("runs", []))
    if value is None:
        return result.get("error", "?").replace("|", "/")
    return f"{value * 1000:.3g}" if value < 1 else f"{value * 1000:.0f}"


def _ratio(cell: dict, tool: str) -> str:
    theirs, mine = median(cell[tool].get("runs", [])), median(cell["ours"]["runs"])
    if mine is None:
        return "-"
    if theirs is None:
        limit = cell[tool].get("limit_s")
        return f"> {limit / mine:.0f}x" if limit else "-"
    return _times(theirs / mine)


def _states(cell: dict) -> str:
    states = cell["ours"].get("states")
    if not states:
        return "-"
    return str(states[0]) if len(states) == 1 else "Σ " + str(sum(states))


def _row(cell: dict) -> str:
    return (
        f"| {cell['family']} | {cell['n']} | {_states(cell)} | {_ms(cell['ours'])} | {_ms(cell['mona'])} | "
        f"{_ms(cell['ltlf2dfa'])} | {_ratio(cell, 'mona')} | {_ratio(cell, 'ltlf2dfa')} |"
    )


HEADER = (
    "| family | n | states (ours) | ours ms | MONA ms | ltlf2dfa ms | MONA/ours | ltlf2dfa/ours |\n"
    "|---|---:|---:|---:|---:|---:|---:|---:|"
)


def table(results: dict) -> str:
    return "\n".join([HEADER, *(_row(cell) for cell in results["cells"])])


def _times(ratio: float) -> str:
    return f"{ratio:.2f}x" if ratio < 1 else f"{ratio:.1f}x" if ratio < 10 else f"{ratio:.0f}x"


def summary(results: dict) -> list[str]:
    """The issue's targets, measured: never slower than MONA; >= 100x and n=64 under 1 s where linear."""
    lines = []
    for name in dict.fromkeys(cell["family"] for cell in results["cells"]):
        rows = [c for c in results["cells"] if c["family"] == name]
        both = [
            (c["n"], median(c["mona"]["runs"]) / median(c["ours"]["runs"]))
            for c in rows
            if c["ours"]["runs"] and c["mona"].get("runs")
        ]
        if not both:
            continue
        slower = [f"n = {n} ({_times(r)})" for n, r in both if r < 1]
        line = (
            f"- **{name}**: MONA/ours {_times(min(r for _, r in both))} to {_times(max(r for _, r in both))}"
        )
        line += f"; slower than MONA at {', '.join(slower)}" if slower else "; never slower than MONA"
        if rows[0]["linear"]:
            n_last, r_last = both[-1]
            line += f"; {_times(r_last)} at n = {n_last}, the largest n both finished"
            at_64 = [median(c["ours"]["runs"]) for c in rows if c["n"] == 64 and c["ours"]["runs"]]
            if at_64:
                line += f"; ours at n = 64: {at_64[0] * 1000:.0f} ms"
        lines.append(line + ".")
    return lines


NOTES = """\
The two cores are shared with other developers' processes while this ran (builds, tests, training), so
absolute times are noisy; ours and MONA ran round-robin on the same formulas in the same run (each round
times every row once with ours and, in {repeats} of the {repeats_ours} rounds spread over the run, once
with MONA), ltlf2dfa after them, and the ratios are the numbers to read. Times are medians:
{repeats_ours} repeats for ours, up to {repeats} for the others (one run once a run took over 5 s).

- `ours`: `rbplatform.logic.compile_dfa(text)` (parse, derivatives, minimization), in a fresh process
  per repeat (no cache survives), after one warm-up compile of an unrelated formula, with a garbage
  collection before each formula.
- `MONA`: the `mona -q -u -w` process alone on ltlf2dfa's MONA program (process start-up included,
  about 2-3 ms; writing the program file is not).
- `ltlf2dfa`: its parse + `to_dfa()` end to end (MONA, then its output parsing and sympy guard
  simplification), in a subprocess importing a private copy of the package.
- A timeout is {timeout:g} s for ours, MONA and the ltlf2dfa subprocess (its MONA call gives up at
  30 s); the larger n of that family are then skipped for that tool. `> Nx` is the lower bound
  timeout / ours.
- Random formulas: five seeded formulas of n operators over five atoms per row (times and states
  summed); `tests/logic/formula_gen.py` builds every family.
- Raw numbers: `benchmarks/results/bench_compile.json`."""


def write_docs(results: dict, markdown: str, command: str) -> None:
    m = results["machine"]
    section = "\n".join(
        [
            SECTION,
            "",
            f"Command: `{command}` ({m['date']}, compiler at commit {m['commit']}).",
            "",
            f"Machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, {m['platform']}; "
            f"{m['mona']} (Debian), ltlf2dfa {m['ltlf2dfa']}. Load average (1, 5, 15 min) at the start: "
            f"{', '.join(f'{x:.1f}' for x in m['load_average_at_start'])}, at the end: "
            f"{', '.join(f'{x:.1f}' for x in m['load_average_at_end'])}.",
            "",
            NOTES.format(
                repeats_ours=results["repeats"] + EXTRA_OURS,
                repeats=results["repeats"],
                timeout=results["timeout_s"],
            ),
            "",
            markdown,
            "",
            *summary(results),
            "",
        ]
    )
    text = DOCS.read_text(encoding="utf-8") if DOCS.exists() else "# Benchmarks\n"
    if SECTION in text:
        start = text.index(SECTION)
        rest = text.find("\n## ", start + len(SECTION))
        text = text[:start] + section + (text[rest + 1 :] if rest != -1 else "")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    DOCS.write_text(text.rstrip("\n") + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per run for ours and MONA")
    parser.add_argument("--quick", action="store_true", help="small n only (a smoke test)")
    parser.add_argument("--docs", action="store_true", help="rewrite the section of docs/benchmarks.md")
    parser.add_argument("--worker", choices=("ours", "ltlf2dfa"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        _worker_main(args.worker)
        return
    if MONA is None:
        raise SystemExit("this benchmark needs Debian's `mona` (apt-get install mona)")
    results = run(args)
    markdown = table(results)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    print(markdown)
    print("\n".join(summary(results)))
    if args.docs:
        command = ".venv/bin/python benchmarks/bench_compile.py" + (" --quick" if args.quick else "")
        command += f" --repeats {args.repeats}" if args.repeats != 3 else ""
        write_docs(results, markdown, command + " --docs")


if __name__ == "__main__":
    main()
