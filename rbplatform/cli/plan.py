"""``rbp plan``: act on a specification without learning — plan it on seeded episodes, execute, check.

    rbp plan --env BabyAI-GoToRedBall-v0 --episodes 20 --seed 0                  # the level's own mission
    rbp plan --env BabyAI-GoToRedBall-v0 --sentence "go to a box and then open it" --episodes 5 --json
    rbp plan --env BabyAI-PickupLoc-v0 --formula "F carrying_object" --bolt "never go to a box"
    rbp plan --env BabyAI-GoTo-v0 --translator nlp --sentence "go to the ball left of the box" --gif gifs/

The environment plugin supplies the world model through its optional ``planning_episode`` hook
(:mod:`rbplatform.planning`); without ``--sentence``/``--formula`` the goal is the level's own mission, and
the mission always ends the episode (a plan must satisfy the goal by the step the mission succeeds). Each
episode (seeds S..S+N-1) is planned, executed through the environment's own step — replanning from the
current state when the automata move elsewhere than planned — and checked: every goal rule's DFA on the real
fluents, and the environment's own success signal. A specification that no plan can satisfy is reported in
English with the automaton state where the search got stuck.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
from collections.abc import Callable, Iterator
from functools import cache, partial
from pathlib import Path
from typing import Any

from rbplatform import plugins
from rbplatform.cli.plugin_options import add_translator_arguments, translator_from
from rbplatform.errors import RbpError
from rbplatform.translate import TranslationError

HELP = "plan a specification on seeded episodes of an environment, execute the plans and check them"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, metavar="ID", help="the environment id, e.g. BabyAI-GoTo-v0")
    parser.add_argument(
        "--env-plugin",
        metavar="NAME",
        help="the rbplatform.envs plugin (default: the one installed plugin with a planning_episode hook)",
    )
    goal = parser.add_mutually_exclusive_group()
    goal.add_argument("--sentence", help="the goal in English, read by --translator")
    goal.add_argument("--formula", help="the goal as an LTLf formula over the domain's fluents")
    goal.add_argument(
        "--translate-missions",
        action="store_true",
        help="the goal is each level's mission text read by --translator (not the env's own mission formula)",
    )
    parser.add_argument(
        "--bolt", action="append", default=[], metavar="SENTENCE", help="a bolt to keep as well (repeatable)"
    )
    parser.add_argument(
        "--bolt-formula", action="append", default=[], metavar="F", help="a bolt as a formula (repeatable)"
    )
    add_translator_arguments(parser, default="cfg")
    parser.add_argument("--episodes", type=_positive, default=10, metavar="N", help="episodes (default 10)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="the first seed (default 0)")
    parser.add_argument(
        "--max-nodes",
        type=_positive,
        default=50_000,
        metavar="M",
        help="product states a search may expand (default 50000); past it the episode is undecided",
    )
    parser.add_argument(
        "--strategy",
        choices=("bfs", "astar", "progressive"),
        default="progressive",
        help="rbplatform.planning's search (default progressive: stage by stage along the automaton)",
    )
    parser.add_argument(
        "--weight",
        type=float,
        default=2.0,
        metavar="W",
        help="best-first searches order by g + W * h (default 2: much faster than 1 on big levels, plans a "
        "little longer; 1 with --strategy astar: shortest plans when the estimates are lower bounds)",
    )
    parser.add_argument("--json", action="store_true", help="one JSON object per episode, then the summary")
    parser.add_argument(
        "--gif", metavar="DIR", help="film the executed plans of the first --gif-episodes episodes into DIR"
    )
    parser.add_argument("--gif-episodes", type=_positive, default=3, metavar="N", help="(default 3)")
    parser.add_argument(
        "--record",
        metavar="FILE.jsonl",
        help="write each executed episode's fluent trace over the specification's atoms, labelled by whether "
        "it was satisfied (a trace file for rbp learn-bolt)",
    )


def _positive(value: str) -> int:
    if not value.isdigit() or int(value) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {value!r}")
    return int(value)


def run(args: argparse.Namespace) -> int:
    planner = Planner.of(args.env_plugin, args)
    rows = []
    with _trace_file(args.record) as record:
        for k, seed in enumerate(range(args.seed, args.seed + args.episodes)):
            gif = (
                Path(args.gif) / f"{args.env}-seed{seed}.gif" if args.gif and k < args.gif_episodes else None
            )
            row = planner.episode(args.env, seed, gif=gif, record=record)
            rows.append(row)
            print(json.dumps(row) if args.json else _row_text(row), flush=True)
    summary = summarise(rows)
    if args.json:
        print(json.dumps({"summary": summary}))
    else:
        print(_summary_text(args.env, summary))
    return 0


class Planner:
    """What ``rbp plan`` plans: the env plugin's hook, the goal and bolt formulas, the domain's English."""

    def __init__(self, hook: Any, goal: list[str], bolts: list[str], describe: Any, options: dict[str, Any]):
        self.hook, self.goal, self.bolts, self.describe = hook, goal, bolts, describe
        self.max_nodes, self.strategy = options["max_nodes"], options["strategy"]
        self.weight = options.get("weight", 2.0)
        self.title: str | None = options.get("title")
        self.read_mission = options.get("read_mission")  # text -> Translation: plan the mission as translated

    @classmethod
    def of(cls, env_plugin: str | None, args: argparse.Namespace) -> Planner:
        from rbplatform.logic import compile_dfa, render
        from rbplatform.planning import episode_hook

        name, hook = episode_hook(env_plugin)
        fluents = getattr(hook, "fluents", None)
        vocabulary = plugins.load("fluents", fluents).vocabulary() if fluents else None
        texts = [args.sentence] if args.sentence else []
        texts += args.bolt
        translated, reader = {}, None
        if texts or args.translate_missions:
            if vocabulary is None:
                raise RbpError(f"the {name!r} env plugin names no fluents vocabulary to read sentences in")
            translator = translator_from(args)
            translated = {t: str(translator.translate(t, vocabulary).formula) for t in texts}
            if args.translate_missions:
                reader = partial(translator.translate, vocabulary=vocabulary)
        goal = [translated[args.sentence]] if args.sentence else ([args.formula] if args.formula else [])
        title = args.sentence or args.formula
        bolts = [translated[t] for t in args.bolt] + list(args.bolt_formula)
        for formula in goal + bolts:
            dfa = compile_dfa(formula)  # a bad formula is one error line, before any episode
            if vocabulary is not None:
                vocabulary.check(list(dfa.atoms))
        describe = vocabulary.describe if vocabulary is not None else render.plain_words
        options = {"max_nodes": args.max_nodes, "strategy": args.strategy, "weight": args.weight}
        return cls(hook, goal, bolts, describe, options | {"title": title, "read_mission": reader})

    def episode(
        self, env_id: str, seed: int, gif: Path | None = None, record: Callable[[str], None] | None = None
    ) -> dict[str, Any]:
        """Plan, execute and check one episode: its row; with ``gif``, the executed plan filmed there; with
        ``record``, its fluent trace over the specification's atoms given to it as a trace-file line."""
        from rbplatform.learning import trace_line
        from rbplatform.planning import follow, replay, stuck_report

        atoms = sorted({a for f in self.goal + self.bolts for a in _dfa(f).atoms})
        episode = self.hook(env_id, seed=seed, atoms=atoms)
        if not self.goal and episode.mission is None:
            raise RbpError(f"{env_id} has no mission formula: give the goal with --sentence or --formula")
        mission = episode.mission
        if not self.goal and self.read_mission is not None:
            try:
                mission = str(self.read_mission(episode.mission_text).formula)
            except TranslationError as exc:
                why = f"the translator cannot read the mission: {exc}"
                return {"seed": seed, "mission": episode.mission_text, "goal": [], "status": "untranslated",
                        "satisfied": False, "success": False, "length": 0, "plan_ms": 0.0, "expanded": 0,
                        "replans": 0, "explanation": why}  # fmt: skip
        goal_formulas = (self.goal or [mission]) + self.bolts
        ends = _dfa(episode.mission) if episode.mission is not None else None
        goal = [_dfa(f) for f in goal_formulas]
        done = follow(
            episode, goal, ends=ends, max_nodes=self.max_nodes, strategy=self.strategy, weight=self.weight
        )
        row: dict[str, Any] = {"seed": seed, "mission": episode.mission_text, "goal": goal_formulas}
        row.update(done.as_dict())
        if gif is not None:
            from rbplatform.train.recording import film_plan, save_gif

            title = self.title or f"mission: {episode.mission_text}"
            frames = film_plan(self.hook(env_id, seed=seed, atoms=atoms), done.actions, goal, title)
            row["gif"] = str(save_gif(frames, gif))
        if record is not None and done.actions:
            spec = sorted({a for g in goal for a in g.atoms})
            fresh = self.hook(env_id, seed=seed, atoms=atoms)
            columns = [fresh.atoms.index(a) for a in spec]
            steps = [
                {a for a, i in zip(spec, columns, strict=True) if out.fluents[i]}
                for out in replay(fresh, done.actions)
            ]
            record(trace_line(steps, bool(done.satisfied)))
        if done.unresolved:
            row["explanation"] = f"unsatisfiable in this level: nothing here is {', '.join(done.unresolved)}"
        elif done.status != "done":
            why = stuck_report(goal, done.stuck, self.describe)
            if done.status == "unsatisfiable":
                row["explanation"] = f"unsatisfiable in this level within {episode.steps_left} steps: {why}"
            elif done.status == "unknown":
                row["explanation"] = f"not decided: the search stopped at --max-nodes {self.max_nodes}; {why}"
            else:
                row["explanation"] = f"execution kept diverging from the plan; {why}"
        return row


@contextlib.contextmanager
def _trace_file(path: str | None) -> Iterator[Callable[[str], None] | None]:
    """A writer of trace lines to ``path``, each flushed as it comes (None without a path)."""
    if path is None:
        yield None
        return
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        out = open(path, "w", encoding="utf-8")  # noqa: SIM115 (closed below, after the episodes)
    except OSError as exc:
        raise RbpError(f"cannot write {path}: {exc.strerror or exc}") from None
    with out:
        yield lambda line: (out.write(line + "\n"), out.flush())


@cache
def _dfa(formula: str) -> Any:
    from rbplatform.logic import compile_dfa

    return compile_dfa(formula)


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and medians over episode rows."""
    executed = [r for r in rows if r["status"] == "done"]
    lengths = [r["length"] for r in executed]
    times = [r["plan_ms"] for r in rows]
    return {
        "episodes": len(rows),
        "planned": len(executed),
        "success": sum(r["success"] for r in rows),
        "satisfied": sum(r["satisfied"] for r in rows),
        "unsatisfiable": sum(r["status"] == "unsatisfiable" for r in rows),
        "unknown": sum(r["status"] in ("unknown", "diverged") for r in rows),
        "untranslated": sum(r["status"] == "untranslated" for r in rows),
        "replans": sum(r["replans"] for r in rows),
        "length_median": statistics.median(lengths) if lengths else None,
        "plan_ms_median": round(statistics.median(times), 3) if times else None,
        "plan_ms_max": round(max(times), 3) if times else None,
    }


def _row_text(row: dict[str, Any]) -> str:
    verdict = "satisfied" if row["satisfied"] else "NOT satisfied"
    success = "success" if row["success"] else "no success"
    text = (
        f"seed {row['seed']:>5}  {row['status']:<13} {verdict:<13} {success:<10}  "
        f"{row['length']:>4} steps  {row['plan_ms']:>9.1f} ms  {row['mission']}"
    )
    if "explanation" in row:
        text += f"\n             {row['explanation']}"
    return text


def _summary_text(env_id: str, s: dict[str, Any]) -> str:
    n = s["episodes"]
    length = "-" if s["length_median"] is None else f"{s['length_median']:g}"
    return (
        f"{env_id}: {n} episodes; planned {s['planned']}, success (the environment's) {s['success']}/{n}, "
        f"specification satisfied {s['satisfied']}/{n}; unsatisfiable {s['unsatisfiable']}, undecided "
        f"{s['unknown']}"
        + (f", untranslated {s['untranslated']}" if s["untranslated"] else "")
        + f"; replans {s['replans']}; plan length median {length}; planning time median "
        f"{s['plan_ms_median']:.1f} ms, max {s['plan_ms_max']:.1f} ms"
    )
