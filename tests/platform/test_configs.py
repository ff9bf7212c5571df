"""Where ``rbp-train`` finds its configs: in the package (a wheel too) and in installed config packages."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
import yaml
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from rbplatform.plugins import PluginError
from rbplatform.train import configs

CHECKOUT = Path(__file__).resolve().parents[2]
APP = [sys.executable, "-m", "rbplatform.train.app"]
SOURCE_COPY_IGNORES = shutil.ignore_patterns(
    ".git", ".venv", "__pycache__", "*.egg-info", "build", "dist", ".hypothesis", ".ruff_cache",
    ".pytest_cache", "outputs", "multirun", "mlruns*", "mlartifacts",
)  # fmt: skip


def _run(args: list[str], cwd: Path, site: Path | None = None, timeout: float = 120):
    """``args`` in a fresh process with ``site`` first on its path, from ``cwd`` (outside the checkout)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if site is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")]))
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _composed(out: subprocess.CompletedProcess[str]) -> dict:
    assert out.returncode == 0, out.stderr
    return yaml.safe_load(out.stdout)


def _sources(cfg: dict) -> list[str]:
    return [f"{s['schema']}://{s['path']}" for s in cfg["hydra"]["runtime"]["config_sources"]]


def _install_by_hand(
    site: Path, distribution: str, entry_points: dict[str, str], files: dict[str, str]
) -> Path:
    """A distribution installed as pip lays it out: files, and a ``.dist-info`` with its entry points."""
    for rel, text in files.items():
        (site / rel).parent.mkdir(parents=True, exist_ok=True)
        (site / rel).write_text(text)
    info = site / f"{distribution.replace('-', '_')}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {distribution}\nVersion: 1.0\n")
    lines = "".join(f"{name} = {value}\n" for name, value in entry_points.items())
    (info / "entry_points.txt").write_text(f"[rbplatform.configs]\n{lines}")
    return site


# -- rbplatform's own configs travel with the package --------------------------------------------------------
def test_every_package_of_the_source_tree_is_listed() -> None:
    listed = tomllib.loads((CHECKOUT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    in_tree = {
        ".".join(p.parent.relative_to(CHECKOUT).parts) for p in (CHECKOUT / "rbplatform").rglob("__init__.py")
    }
    assert set(listed) == in_tree | {"rbplatform.conf"}


def _build_wheel(tmp_path: Path) -> Path:
    """A wheel of rbplatform built from a copy of the checkout (the build writes into its source)."""
    shutil.copytree(CHECKOUT, tmp_path / "source", ignore=SOURCE_COPY_IGNORES)
    pip_wheel = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
    build = _run([*pip_wheel, "-w", "dist", str(tmp_path / "source")], cwd=tmp_path)
    assert build.returncode == 0, build.stderr
    (wheel,) = (tmp_path / "dist").glob("rbplatform-*.whl")
    return wheel


def _required_names(metadata: str) -> set[str]:
    """The distributions a wheel's METADATA requires, extras included, lower-cased."""
    fields = (line.split(":", 1)[1] for line in metadata.splitlines() if line.startswith("Requires-Dist:"))
    return {re.split(r"[\s<>=!~;\[(]", field.strip(), maxsplit=1)[0].lower() for field in fields}


def test_the_wheel_carries_the_configs_and_trains_from_them(tmp_path: Path) -> None:
    wheel = _build_wheel(tmp_path)
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        metadata = archive.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    conf = CHECKOUT / "conf"
    conf_yaml = {f"rbplatform/conf/{p.relative_to(conf)}" for p in conf.rglob("*.yaml")}
    assert {"rbplatform/conf/config.yaml", "rbplatform/conf/experiment/open_box.yaml"} <= conf_yaml
    assert conf_yaml == {n for n in names if n.startswith("rbplatform/conf/") and n.endswith(".yaml")}
    assert "rbplatform/conf/__init__.py" in names
    dist_info = wheel.name.split("-py")[0] + ".dist-info"
    assert {n.split("/")[0] for n in names} == {"rbplatform", dist_info}  # no tests, plugins, docs
    assert not [n for n in names if "corridor" in n]  # the template plugin's configs are its own
    assert not _required_names(metadata) & {"minigrid", "gymnasium", "stanza"}

    target = tmp_path / "site"
    install = _run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
        tmp_path,
    )
    assert install.returncode == 0, install.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    imported = (
        "import json, rbplatform, rbplatform.conf as c; print(json.dumps([rbplatform.__file__, c.__file__]))"
    )
    where = _run([sys.executable, "-c", imported], elsewhere, site=target)
    assert where.returncode == 0, where.stderr
    assert all(Path(f).is_relative_to(target) for f in json.loads(where.stdout)), where.stdout

    cfg = _composed(_run([*APP, "--cfg", "all", "experiment=open_box"], elsewhere, site=target))
    preset = yaml.safe_load((CHECKOUT / "conf/bolt/open_box.yaml").read_text())
    assert cfg["bolt"]["specs"] == preset["specs"]
    assert (cfg["env"]["id"], cfg["logger"]["experiment_name"], cfg["algo"]["total_frames"]) == (
        "BabyAI-GoToRedBall-v0",
        "open_box",
        500000,
    )
    assert _sources(cfg)[1] == "pkg://rbplatform.conf"
    assert not (elsewhere / "outputs").exists()


# -- a third party's configs, found with no flag -------------------------------------------------------------
def test_the_plugins_preset_composes_with_no_flag_beside_a_users_search_path(tmp_path: Path) -> None:
    """rbp-example's preset needs no flag; ``--config-dir`` and ``hydra.searchpath`` still add configs."""
    searched, config_dir = tmp_path / "searched", tmp_path / "config_dir"
    (searched / "env").mkdir(parents=True)
    (searched / "env/mine.yaml").write_text("plugin: corridor\nid: corridor-5\nnum_envs: 2\noptions: {}\n")
    (config_dir / "translator").mkdir(parents=True)
    (config_dir / "translator/mine.yaml").write_text("plugin: sequence\noptions: {}\n")
    out = _run(
        [
            *APP,
            "--cfg",
            "all",
            "--config-dir",
            str(config_dir),
            "experiment=corridor_back",
            "env=mine",
            "translator=mine",
            f"hydra.searchpath=[file://{searched}]",
        ],
        tmp_path,
    )
    cfg = _composed(out)
    assert (cfg["env"]["id"], cfg["translator"]["plugin"], cfg["fluents"]["plugin"]) == (
        "corridor-5",
        "sequence",
        "corridor",
    )
    assert (cfg["agent"]["plugin"], cfg["logger"]["experiment_name"]) == ("mlp", "corridor_back")
    assert cfg["bolt"]["specs"] == [{"name": "back", "formula": "F(at_blue & X at_green)"}]
    algo = cfg["algo"]
    assert (algo["frames_per_batch"], algo["minibatch_size"], algo["total_frames"]) == (512, 128, 6144)
    sources = _sources(cfg)
    packages = [s for s in sources if s.startswith("pkg://rbp_")]  # the installed config packages, in order
    assert "pkg://rbp_example.conf" in packages
    assert sources[1 : 4 + len(packages)] == [
        "pkg://rbplatform.conf",
        *packages,
        f"file://{config_dir}",
        f"file://{searched}",
    ]


def test_compose_sees_the_config_packages_and_lists_their_options() -> None:
    assert configs.compose(["experiment=corridor_back"]).env.plugin == "corridor"
    assert {"corridor_back", "open_box"} <= set(configs.group_options("experiment"))
    found = [(p.name, p.distribution, p.module) for p in configs.config_packages()]
    assert ("example", "rbp-example", "rbp_example.conf") in found and found == sorted(found)


def test_rbplatforms_configs_win_then_packages_in_entry_point_order(tmp_path: Path, monkeypatch) -> None:
    clashing = "plugin: corridor\nid: {id}\nnum_envs: 1\noptions: {{}}\n"
    site = _install_by_hand(
        tmp_path,
        "rbp-shadow-fixture",
        {"shadow": "rbp_shadow_conf"},  # "example" sorts first
        {
            "rbp_shadow_conf/__init__.py": "",
            "rbp_shadow_conf/env/babyai.yaml": clashing.format(id="never-read"),
            "rbp_shadow_conf/env/corridor.yaml": clashing.format(id="never-read-either"),
            "rbp_shadow_conf/env/shadow.yaml": clashing.format(id="shadow-3"),
        },
    )
    monkeypatch.syspath_prepend(str(site))
    assert configs.compose(["env=babyai"]).env.id == "BabyAI-GoToRedBall-v0"
    assert configs.compose(["env=corridor"]).env.id == "corridor-8"
    assert configs.compose(["env=shadow"]).env.id == "shadow-3"


def test_other_hydra_apps_do_not_see_the_config_packages(tmp_path: Path) -> None:
    configs.register_search_path()
    (tmp_path / "config.yaml").write_text("x: 1\n")
    with initialize_config_dir(str(tmp_path), version_base=None):
        hydra = GlobalHydra.instance().hydra
        assert hydra is not None
        paths = [e.path for e in hydra.config_loader.get_search_path().get_path()]
    assert paths == ["pkg://hydra.conf", str(tmp_path), "structured://"]


# -- broken config packages ----------------------------------------------------------------------------------
def test_a_config_package_that_does_not_import_is_one_clear_line(tmp_path: Path, monkeypatch) -> None:
    site = _install_by_hand(tmp_path / "site", "rbp-broken-configs", {"broken": "rbp_no_such_configs"}, {})
    message = (
        "plugin 'broken' in group 'rbplatform.configs' (entry point 'rbp_no_such_configs' of distribution "
        "'rbp-broken-configs') failed to load: ModuleNotFoundError: No module named 'rbp_no_such_configs'"
    )
    out = _run([*APP, "--cfg", "job"], tmp_path, site=site)
    assert out.returncode == 2
    assert out.stderr.strip() == f"rbp-train: error: {message}"
    monkeypatch.syspath_prepend(str(site))
    with pytest.raises(PluginError) as err:
        configs.compose([])
    assert str(err.value) == message


def test_a_config_entry_point_naming_a_module_is_refused(tmp_path: Path, monkeypatch) -> None:
    site = _install_by_hand(
        tmp_path, "rbp-flat-configs", {"flat": "rbp_flat_configs"}, {"rbp_flat_configs.py": ""}
    )
    monkeypatch.syspath_prepend(str(site))
    with pytest.raises(
        PluginError, match=r"config package 'flat' \(entry point 'rbp_flat_configs' of distribution "
    ):
        configs.compose([])


# -- real runs from a plugin's preset: a run, its resumption, a parallel sweep -------------------------------
