"""``rbp plan`` on real BabyAI levels: plans that minigrid runs to success, the English of an impossible goal,
one clear error line for bad input."""

from __future__ import annotations

import json

import pytest

from rbp_babyai.planner import BabyAIEpisode
from rbplatform.cli import main
from rbplatform.logic import compile_dfa, equivalent, parse
from rbplatform.planning import Outcome, follow


def plan_json(capsys, *argv: str) -> tuple[int, list[dict], str]:
    code = main(["plan", *argv, "--json"])
    out, err = capsys.readouterr()
    return code, [json.loads(line) for line in out.splitlines()], err


def test_the_missions_of_a_small_level_are_planned_executed_and_checked(capsys):
    code, rows, _ = plan_json(capsys, "--env", "BabyAI-GoToLocal-v0", "--episodes", "4", "--seed", "3")
    assert code == 0
    episodes, summary = rows[:-1], rows[-1]["summary"]
    assert [r["seed"] for r in episodes] == [3, 4, 5, 6]
    for r in episodes:  # minigrid's own success, and the mission's DFA on the fluents minigrid produced
        assert r["status"] == "done" and r["success"] and r["satisfied"], r
        assert r["goal"] == [_mission("BabyAI-GoToLocal-v0", r["seed"])]
        assert 1 <= r["length"] <= 64 and r["plan_ms"] >= 0
    assert summary["episodes"] == 4 and summary["success"] == summary["satisfied"] == 4


def _mission(level: str, seed: int) -> str:
    return BabyAIEpisode(level, seed=seed).mission


def test_a_bolt_is_kept_on_the_way_to_the_mission(capsys):
    code, rows, _ = plan_json(
        capsys, "--env", "BabyAI-GoToRedBall-v0", "--formula", "F(at_box & X opened_box)", "--seed", "1",
        "--episodes", "2",
    )  # fmt: skip
    assert code == 0 and all(r["success"] and r["satisfied"] for r in rows[:-1]), rows


def test_an_unsatisfiable_specification_is_reported_in_english(capsys):
    code = main(
        ["plan", "--env", "BabyAI-GoToRedBall-v0", "--formula", "F at_purple_door", "--episodes", "1"]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "unsatisfiable in this level within 64 steps" in out
    assert "stuck at its start" in out and "be at the purple door" in out  # the vocabulary's English


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "BabyAI-GoToRedBal-v0"], "unknown BabyAI/MiniGrid level 'BabyAI-GoToRedBal-v0'"),
        (["--env", "BabyAI-GoToRedBall-v0", "--formula", "F (at_box &"], "rbp plan: error: "),
        (["--env", "BabyAI-GoToRedBall-v0", "--formula", "F at_boxx"], "at_boxx"),
        (["--env", "BabyAI-GoToRedBall-v0", "--env-plugin", "corridor"], "no planning_episode hook"),
    ],
)
def test_bad_input_is_one_error_and_exit_2(capsys, argv, message):
    assert main(["plan", *argv, "--episodes", "1"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("rbp plan: error: ") and message in err.splitlines()[0]
    assert "Traceback" not in err  # a formula's error may point at its column on the lines below


class _Slippery(BabyAIEpisode):
    """The real level, except that the first forward move is taken as a right turn: the plan goes wrong."""

    slipped = False

    def step(self, action: int) -> Outcome:
        if action == 2 and not self.slipped:
            self.slipped = True
            action = 1
        return super().step(action)


def test_execution_that_leaves_the_plan_is_replanned_from_where_it_is():
    episode = _Slippery("BabyAI-GoToRedBall-v0", seed=0, atoms=["at_box"])
    goal = compile_dfa("F at_box & F at_red_ball")  # two automaton moves, the second after the slip
    done = follow(episode, [goal], ends=compile_dfa(episode.mission), strategy="astar")
    assert done.replans >= 1 and done.success and done.satisfied, done


def test_gifs_film_the_executed_plans_with_the_automaton_state(capsys, tmp_path):
    import imageio.v2 as imageio

    code, rows, _ = plan_json(
        capsys, "--env", "BabyAI-GoToRedBall-v0", "--formula", "F(at_box & X opened_box)", "--seed", "1",
        "--episodes", "2", "--gif", str(tmp_path), "--gif-episodes", "1",
    )  # fmt: skip
    assert code == 0
    first, second = rows[:-1]
    assert "gif" not in second and first["gif"] == str(tmp_path / "BabyAI-GoToRedBall-v0-seed1.gif")
    frames = imageio.mimread(first["gif"])
    assert len(frames) == first["length"] + 1  # the start, then one frame after each action
    assert frames[0].shape[1] >= 256 and frames[0].shape[2] == 3
    # the caption band differs between the first frame (state 0) and the last (accepting)
    assert (frames[0][:34] != frames[-1][:34]).any()


def test_record_writes_the_executed_traces_for_learning_a_bolt(capsys, tmp_path):
    from rbplatform.learning import read_traces

    path = tmp_path / "expert" / "traces.jsonl"
    code, rows, _ = plan_json(
        capsys, "--env", "BabyAI-GoToRedBall-v0", "--formula", "F(at_box & X opened_box)", "--seed", "0",
        "--episodes", "3", "--record", str(path),
    )  # fmt: skip
    assert code == 0
    traces = read_traces(path)
    dfa = compile_dfa("F(at_box & X opened_box)")
    assert len(traces) == 3
    for trace, row in zip(traces, rows[:-1], strict=True):
        assert trace.label is row["satisfied"] is True and len(trace.steps) == row["length"]
        assert dfa.accepts([set(s) for s in trace.steps]) and set().union(*trace.steps) <= set(dfa.atoms)


def test_translated_missions_are_planned_and_a_mission_the_translator_cannot_read_is_said(capsys):
    code, rows, _ = plan_json(
        capsys, "--env", "BabyAI-SynthSeq-v0", "--translate-missions", "--translator", "cfg",
        "--episodes", "2",
    )  # fmt: skip
    assert code == 0
    for r in rows[:-1]:  # the translator's formula, not the env's own: the same language, so the same outcome
        (goal,) = r["goal"]
        assert equivalent(parse(goal), parse(_mission("BabyAI-SynthSeq-v0", r["seed"])))
        assert r["status"] == "done" and r["success"] and r["satisfied"], r
    code, rows, _ = plan_json(
        capsys, "--env", "BabyAI-GoToLocal-v0", "--translate-missions", "--translator", "games",
        "--episodes", "1",
    )  # fmt: skip
    (row,), summary = rows[:-1], rows[-1]["summary"]
    assert code == 0 and row["status"] == "untranslated" and not row["satisfied"] and not row["success"]
    assert row["explanation"].startswith("the translator cannot read the mission: expected a Breakout")
    assert summary["untranslated"] == 1 and summary["planned"] == 0
