"""``python -m rbplatform.train.compare`` on a real MLflow SQLite store: the table, filters and errors."""

from __future__ import annotations

import json
import runpy
import sys
import time

import pytest
from mlflow.entities import Metric, Param
from mlflow.tracking import MlflowClient

from rbplatform.train import compare
from rbplatform.train.compare import Group, parse_group

STEPS = (100, 200, 300, 400)
# each run: (params, status, {metric: its history at STEPS, or one final value})
VANILLA = [
    ({"seed": "1"}, "FINISHED", {"train/success_rate": [0.0, 0.2, 0.4, 0.6], "eval/success_rate": 0.5}),
    ({"seed": "2"}, "FINISHED", {"train/success_rate": [0.0, 0.2, 0.6, 0.8], "eval/success_rate": 0.75}),
    ({"seed": "3"}, "FINISHED", {"train/success_rate": [0.2, 0.4, 0.8, 1.0], "eval/success_rate": 1.0}),
    ({"seed": "4"}, "RUNNING", {"train/success_rate": [9.0]}),  # not finished: never selected
    ({"seed": "5"}, "FAILED", {"train/success_rate": [9.0]}),
]


def _open_box(seed: str, mode: str, bolt: list[float], final: float, success: list[float]):
    params = {"seed": seed, "bolt.reward_mode": mode, "bolt.reward": "1.0"}
    metrics = {"train/bolt_box_satisfaction": bolt, "eval/bolt_box_satisfaction": final}
    return params, "FINISHED", {**metrics, "train/success_rate": success}


OPEN_BOX = [
    _open_box("1", "terminal", [0.1, 0.3], 0.2, [0.2, 0.4]),
    _open_box("2", "terminal", [0.3, 0.5], 0.4, [0.4, 0.4]),
    _open_box("1", "shaping", [0.6, 0.8], 0.9, [0.5, 0.5]),
    _open_box("2", "shaping", [0.8, 1.0], 1.0, [0.5, 1.0]),
]


@pytest.fixture(scope="module")
def store(tmp_path_factory, new_store):
    """The tracking URI of one store for the module, and the run ids by (experiment, seed, mode)."""
    uri = new_store(tmp_path_factory.mktemp("compare") / "m.db")
    client = MlflowClient(uri)
    ids = {}
    now = int(time.time() * 1000)
    for name, runs in (("vanilla", VANILLA), ("open_box", OPEN_BOX)):
        exp = client.create_experiment(name)
        for params, status, metrics in runs:
            run = client.create_run(exp, tags={"rbp.env": "corridor"}).info.run_id
            points = []
            for key, values in metrics.items():
                if isinstance(values, float):
                    points.append(Metric(key, values, now, 0))
                    points.append(Metric(key + "_ci_low", 0.0, now, 0))
                else:
                    points += [Metric(key, v, now, step) for v, step in zip(values, STEPS, strict=False)]
            client.log_batch(run, metrics=points, params=[Param(k, v) for k, v in params.items()])
            if status != "RUNNING":
                client.set_terminated(run, status)
            ids[name, params["seed"], params.get("bolt.reward_mode")] = run
        if name == "vanilla":  # a sweep's parent run: finished, but not a run of the comparison
            parent = client.create_run(exp, tags={"rbp.role": "sweep"}).info.run_id
            client.set_terminated(parent)
    client.set_terminated(client.create_run(client.create_experiment("unfinished")).info.run_id, "KILLED")
    client.create_run(client.get_experiment_by_name("unfinished").experiment_id)
    return uri, ids


def run(capsys, uri: str, *args: str) -> tuple[int, str, str]:
    status = compare.main(["--tracking-uri", uri, *args])
    out, err = capsys.readouterr()
    return status, out, err


def table(out: str) -> dict[str, dict[str, str]]:
    """The printed Markdown table as ``{group: {column: cell}}``."""
    header, _, *rows = out.strip().splitlines()
    columns = [c.strip() for c in header.strip("|").split("|")]
    cells = [[c.strip() for c in row.strip("|").split("|")] for row in rows]
    return {row[0]: dict(zip(columns[1:], row[1:], strict=True)) for row in cells}


def test_the_table_gives_mean_and_spread_over_the_finished_runs(store, capsys, tmp_path):
    uri, _ = store
    status, out, err = run(
        capsys,
        uri,
        *("--group", "vanilla=vanilla", "--group", "shaping=open_box:bolt.reward_mode=shaping@box"),
        *(
            "--metric",
            "train/success_rate",
            "--smooth",
            "1",
            "--last",
            "2",
            "--out",
            str(tmp_path / "fig.png"),
        ),
    )
    assert status == 0, err
    rows = table(out)
    assert rows["vanilla"] == {
        "runs": "3",  # seeds 1-3: not the running, failed or sweep-parent runs
        "eval/success_rate": "0.750 ± 0.250",
        "eval/bolt_<bolt>_satisfaction": "–",
        "train/success_rate": "0.700 ± 0.200",  # last two batches: 0.5, 0.7, 0.9
    }
    assert rows["shaping"] == {
        "runs": "2",
        "eval/success_rate": "–",
        "eval/bolt_<bolt>_satisfaction": "0.950 ± 0.071",  # 0.9 and 1.0
        "train/success_rate": "0.625 ± 0.177",  # 0.5 and 0.75
    }
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_several_filters_select_the_runs_that_pass_them_all(store, capsys, tmp_path):
    uri, ids = store
    out_json = tmp_path / "t.json"
    status, out, err = run(
        capsys,
        uri,
        *("--group", "one=open_box:seed=1:bolt.reward_mode=shaping@box"),
        *("--group", "ones=open_box:bolt.reward=1:rbp.env=corridor:seed=1@box"),  # a number, a tag
        *("--metric", "train/bolt_{bolt}_satisfaction", "--last", "2", "--json", str(out_json)),
    )
    assert status == 0, err
    assert table(out)["one"]["train/bolt_{bolt}_satisfaction"] == "0.700 ± 0.000"
    raw = json.loads(out_json.read_text())
    assert raw["one"]["runs"] == [ids["open_box", "1", "shaping"]]
    assert sorted(raw["ones"]["runs"]) == sorted(
        [ids["open_box", "1", "shaping"], ids["open_box", "1", "terminal"]]
    )
    assert sorted(raw["ones"]["train/bolt_{bolt}_satisfaction"]) == pytest.approx([0.2, 0.7])


def test_smoothing_is_a_moving_mean_before_the_last_batches(store, capsys, tmp_path):
    uri, _ = store
    out_json = tmp_path / "t.json"
    args = ("--group", "v=vanilla", "--metric", "train/success_rate", "--smooth", "2", "--last", "2")
    assert run(capsys, uri, *args, "--json", str(out_json))[0] == 0
    raw = json.loads(out_json.read_text())["v"]
    finals = dict(zip(raw["seeds"], raw["train/success_rate"], strict=True))
    assert finals == pytest.approx({"1": 0.4, "2": 0.55, "3": 0.75})  # e.g. [.1 .3 .5] -> (.3 + .5) / 2


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--group", "x=open_bx"],
            "group 'x': no MLflow experiment 'open_bx' (there are: Default, open_box, ",
        ),
        (
            ["--group", "x=open_box:seed=3"],
            "group 'x': no run matches seed=3 ('open_box' has 4 finished runs; seed is 1, 2)",
        ),
        (
            ["--group", "x=open_box:seed=1:bolt.reward_mode=progress"],
            "no run matches bolt.reward_mode=progress (2 finished runs of 'open_box' with seed=1; "
            "bolt.reward_mode is shaping, terminal)",
        ),
        (["--group", "x=open_box:sed=1"], "no run has a tag or param 'sed' for sed=1 ('open_box' has 4"),
        (["--group", "x=unfinished"], "'unfinished' has no finished run (runs: 1 KILLED, 1 RUNNING)"),
        (["--group", "vanilla"], "--group 'vanilla': expected LABEL=EXPERIMENT[:KEY=VALUE]...[@BOLT]"),
        (["--group", "=vanilla"], "--group '=vanilla': expected LABEL=EXPERIMENT"),
        (["--group", "x=vanilla:seed"], "--group 'x=vanilla:seed': filter 'seed' is not KEY=VALUE"),
        (["--group", "x=open_box@"], "the bolt after '@' must be a bolt name, got ''"),
        (["--group", "x=vanilla", "--group", "x=open_box"], "two groups have the same label: x"),
        (
            ["--group", "x=vanilla", "--metric", "train/nope"],
            "group 'x': none of its 3 runs has metric 'train/nope' "
            "(they have: eval/success_rate, train/success_rate)",
        ),
        (
            ["--group", "x=vanilla", "--metric", "train/bolt_{bolt}_satisfaction"],
            "group 'x': metric 'train/bolt_{bolt}_satisfaction' names {bolt} but the group has no @BOLT",
        ),
        (["--group", "x=vanilla", "--last", "0"], "--smooth and --last must be at least 1"),
    ],
)
def test_what_cannot_be_compared_is_one_line_and_status_2(store, capsys, args, message):
    uri, _ = store
    if "--metric" not in args:
        args = [*args, "--metric", "train/success_rate"]
    status, out, err = run(capsys, uri, *args)
    assert status == 2 and out == ""
    assert err.startswith("compare: error: ") and err.count("\n") == 1, err
    assert message in err, err


def test_the_module_exits_2_and_makes_no_store_for_a_wrong_uri(tmp_path, monkeypatch, capsys):
    missing = f"sqlite:///{tmp_path / 'typo.db'}"
    args = ["--group", "x=vanilla", "--metric", "train/success_rate"]
    monkeypatch.setattr(sys, "argv", ["compare", "--tracking-uri", missing, *args])
    with pytest.raises(SystemExit) as exited:
        runpy.run_module("rbplatform.train.compare", run_name="__main__")
    assert exited.value.code == 2
    assert capsys.readouterr().err == f"compare: error: no MLflow store at {missing} (no such file)\n"
    assert not (tmp_path / "typo.db").exists()


def test_parse_group():
    assert parse_group("b=open_box:seed=1:bolt.reward_mode=shaping@box") == Group(
        "b", "open_box", (("seed", "1"), ("bolt.reward_mode", "shaping")), "box"
    )
    assert parse_group("v=vanilla") == Group("v", "vanilla")
    assert parse_group("v=vanilla:rbp.plugin.envs.corridor=rbp-example==0.1.0") == Group(
        "v", "vanilla", (("rbp.plugin.envs.corridor", "rbp-example==0.1.0"),)
    )
