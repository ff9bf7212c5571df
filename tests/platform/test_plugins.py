"""The registry, exercised through real distributions installed with pip into a temporary target."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rbplatform import plugins
from rbplatform.errors import RbpError

RBP = [sys.executable, "-m", "rbplatform.cli"]

BROKEN = {
    "pyproject.toml": """
        [build-system]
        requires = ["setuptools>=68"]
        build-backend = "setuptools.build_meta"
        [project]
        name = "rbp-broken-fixture"
        version = "9.9.9"
        [project.entry-points."rbplatform.translators"]
        exploding = "rbp_broken_fixture:Exploding"
        [project.entry-points."rbplatform.envs"]
        missing = "rbp_no_such_module:make"
        [project.entry-points."rbplatform.fluents"]
        corridor = "rbp_broken_fixture:Exploding"
        [project.entry-points."rbplatform.configs"]
        missing_conf = "rbp_no_such_module.conf"
    """,
    "rbp_broken_fixture/__init__.py": 'raise RuntimeError("this plugin is broken on purpose")\n',
}


def _write_project(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return root


@pytest.fixture(scope="module")
def broken_site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A site directory holding a really installed, deliberately broken distribution."""
    src = _write_project(tmp_path_factory.mktemp("src"), BROKEN)
    target = tmp_path_factory.mktemp("site")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(src),
        ],
        check=True,
    )
    return target


def _rbp(*args: str, site: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    if site is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    return subprocess.run([*RBP, *args], capture_output=True, text=True, env=env, timeout=120)


def test_version() -> None:
    out = _rbp("--version")
    assert out.returncode == 0
    assert out.stdout.strip().startswith("rbp ")


def test_json_lists_builtin_and_example_plugins_ok() -> None:
    out = _rbp("plugins", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert all(set(r) == {"group", "name", "distribution", "version", "status"} for r in rows)
    by_key = {(r["group"], r["name"]): r for r in rows}
    assert by_key[("rbplatform.envs", "corridor")]["distribution"] == "rbp-example"
    assert by_key[("rbplatform.translators", "sequence")]["status"] == "ok"
    assert by_key[("rbplatform.fluents", "corridor")]["status"] == "ok"
    assert by_key[("rbplatform.configs", "example")]["distribution"] == "rbp-example"
    assert by_key[("rbplatform.configs", "example")]["status"] == "ok"
    assert by_key[("rbplatform.learners", "rpni")]["distribution"] == "rbp-learn"  # the newest group
    broken = [r for r in rows if r["status"] != "ok"]
    assert broken == [], broken


def test_broken_plugin_is_listed_as_broken_and_others_still_load(broken_site: Path) -> None:
    out = _rbp("plugins", "--json", site=broken_site)
    assert out.returncode == 0, out.stderr
    rows = {(r["group"], r["name"], r["distribution"]): r for r in json.loads(out.stdout)}
    exploding = rows[("rbplatform.translators", "exploding", "rbp-broken-fixture")]
    assert exploding["status"] == "broken: RuntimeError: this plugin is broken on purpose"
    assert exploding["version"] == "9.9.9"
    missing = rows[("rbplatform.envs", "missing", "rbp-broken-fixture")]
    assert missing["status"].startswith("broken: ModuleNotFoundError")
    missing_conf = rows[("rbplatform.configs", "missing_conf", "rbp-broken-fixture")]
    assert missing_conf["status"] == "broken: ModuleNotFoundError: No module named 'rbp_no_such_module'"
    assert rows[("rbplatform.envs", "corridor", "rbp-example")]["status"] == "ok"


def test_duplicate_names_name_both_distributions(broken_site: Path) -> None:
    out = _rbp("plugins", "--group", "fluents", "--json", site=broken_site)
    rows = {r["distribution"]: r for r in json.loads(out.stdout) if r["name"] == "corridor"}
    assert rows["rbp-example"]["status"] == "broken: name 'corridor' is also registered by rbp-broken-fixture"
    assert rows["rbp-broken-fixture"]["status"] == "broken: name 'corridor' is also registered by rbp-example"
    code = "from rbplatform import plugins; plugins.load('fluents', 'corridor')"
    env = {**os.environ, "PYTHONPATH": str(broken_site)}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert "registered by both rbp-broken-fixture and rbp-example" in run.stderr


def test_load_failure_names_entry_point_distribution_and_cause(broken_site: Path) -> None:
    code = "from rbplatform import plugins; plugins.load('translators', 'exploding')"
    env = {**os.environ, "PYTHONPATH": str(broken_site)}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert run.returncode != 0
    assert (
        "plugin 'exploding' in group 'rbplatform.translators' (entry point 'rbp_broken_fixture:Exploding' "
        "of distribution 'rbp-broken-fixture') failed to load: RuntimeError: this plugin is broken on purpose"
    ) in run.stderr


def test_unknown_name_lists_available_and_closest() -> None:
    with pytest.raises(plugins.PluginError) as err:
        plugins.load("envs", "coridor")
    message = str(err.value)
    assert "no plugin named 'coridor' in group 'rbplatform.envs'; did you mean 'corridor'?" in message
    assert "available: " in message and "corridor" in message.split("available: ")[1]


def test_unknown_group_is_a_clear_error() -> None:
    with pytest.raises(plugins.PluginError, match="unknown plugin group 'widgets'; the groups are"):
        plugins.available("widgets")


def test_describe_gives_distribution_version_and_doc() -> None:
    info = plugins.describe("envs", "corridor")
    assert (info.distribution, info.version) == ("rbp-example", "0.1.0")
    assert info.value == "rbp_example.env:make"
    assert info.doc.startswith("A corridor of")


def test_cli_reports_errors_without_traceback() -> None:
    out = _rbp("plugins", "--group", "nonsense")
    assert out.returncode == 2
    assert "Traceback" not in out.stderr


def test_build_names_the_options_a_factory_does_not_take() -> None:
    with pytest.raises(
        plugins.PluginError, match=r"'lambda' does not take the option\(s\) \['nonsense'\]; it takes"
    ):
        plugins.build("translators", "lambda", {"nonsense": 1})
    with pytest.raises(
        plugins.PluginError, match=re.escape("'cfg' cannot be built with the options {'x': 1}: the cfg")
    ):
        plugins.build("translators", "cfg", {"x": 1})  # a factory taking **options that refuses them itself
    assert plugins.build("translators", "cfg").name == "cfg"


def test_translator_options_on_the_command_line_are_yaml_values() -> None:
    from rbplatform.cli.plugin_options import parse_options

    assert parse_options(["k=5", "examples=[babyai, dev.jsonl]", "api_key_env=null", "model=smol"]) == {
        "k": 5,
        "examples": ["babyai", "dev.jsonl"],
        "api_key_env": None,
        "model": "smol",
    }
    for bad in ("k", "=5", "k k=1", "x=[1"):
        with pytest.raises(RbpError, match="--option"):
            parse_options([bad])
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rbplatform.cli",
            "eval",
            "--translator",
            "cfg",
            "--option",
            "x=1",
            "--dataset",
            "-",
        ],
        capture_output=True,
        text=True,
    )
    assert (
        out.returncode == 2
        and out.stderr.count("\n") == 1
        and "cannot be built with the options" in out.stderr
    )
