"""Where ``rbp-train`` finds its Hydra configs: rbplatform's own and every installed config package.

rbplatform's configs are the package ``rbplatform.conf`` (the checkout's top-level ``conf/``, package data
in a wheel), which Hydra reads as ``pkg://rbplatform.conf``. A plugin ships config groups (``env/``,
``experiment/``, ...) in a package of its own and names it in the ``rbplatform.configs`` entry-point group::

    [project.entry-points."rbplatform.configs"]
    example = "rbp_example.conf"

:func:`register_search_path` makes Hydra, in this process, put every such package right after
``pkg://rbplatform.conf`` in any config search path that holds it (in entry-point name order, so ahead of
``--config-dir`` and ``hydra.searchpath``). Hydra reads a config from the first source that has it: a
plugin adds options to the groups but cannot replace one of rbplatform's configs (its ``env/babyai.yaml``
is never read). ``rbp-train`` and :func:`compose` register it; nothing is installed in ``hydra_plugins``,
so other Hydra applications never see it. A multirun's jobs, joblib's included, get the search path with
the config loader Hydra hands them.

>>> compose(["experiment=corridor_back"]).env.plugin   # the template plugin's preset
'corridor'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources

from hydra.core.config_search_path import ConfigSearchPath, SearchPathQuery
from hydra.core.plugins import Plugins
from hydra.plugins.search_path_plugin import SearchPathPlugin
from omegaconf import DictConfig

from rbplatform import plugins
from rbplatform.plugins import PluginError
from rbplatform.train import config as _schema  # noqa: F401  (stores the schema conf/config.yaml starts from)

CORE_PACKAGE = "rbplatform.conf"
CORE_SEARCH_PATH = f"pkg://{CORE_PACKAGE}"
PRIMARY_CONFIG = "config"


@dataclass(frozen=True)
class ConfigPackage:
    """One installed package of configs: its entry point, distribution and module."""

    name: str
    distribution: str
    module: str

    @property
    def search_path(self) -> str:
        return f"pkg://{self.module}"


def config_packages() -> list[ConfigPackage]:
    """Every installed config package, in search order; one that does not import is a :class:`PluginError`."""
    found = []
    for info in plugins.available("configs", check=False):
        package = plugins.load("configs", info.name)  # names the entry point and distribution if it fails
        where = f"(entry point {info.value!r} of distribution {info.distribution!r})"
        if not hasattr(package, "__path__"):
            raise PluginError(
                f"config package {info.name!r} {where} is a module, not a package of config groups"
            )
        if not resources.files(package).joinpath("__init__.py").is_file():
            raise PluginError(
                f"config package {info.name!r} {where} has no __init__.py: Hydra cannot read it"
            )
        found.append(ConfigPackage(info.name, info.distribution, package.__name__))
    return found


class PluginConfigsSearchPath(SearchPathPlugin):
    """Puts the installed config packages right after ``pkg://rbplatform.conf`` in a search path with it."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        if not any(element.path == CORE_SEARCH_PATH for element in search_path.get_path()):
            return
        core = SearchPathQuery(provider=None, path=CORE_SEARCH_PATH)
        for package in reversed(config_packages()):  # each one goes right after the core: keep their order
            search_path.append(provider=package.distribution, path=package.search_path, anchor=core)


def register_search_path() -> list[ConfigPackage]:
    """Register :class:`PluginConfigsSearchPath` with Hydra in this process (idempotent).

    Checks the installed config packages first, so a broken one is a :class:`PluginError` here rather than
    a traceback from inside Hydra; returns them.
    """
    packages = config_packages()
    Plugins.instance().register(PluginConfigsSearchPath)
    return packages


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """``rbp-train``'s config for ``overrides`` (rbplatform's configs and every installed config package)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module

    register_search_path()
    with initialize_config_module(CORE_PACKAGE, version_base=None):
        return hydra_compose(PRIMARY_CONFIG, overrides=list(overrides))


def group_options(group: str) -> list[str]:
    """The options of config group ``group`` (e.g. ``experiment``) over every config source, sorted."""
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    register_search_path()
    with initialize_config_module(CORE_PACKAGE, version_base=None):
        hydra = GlobalHydra.instance().hydra
        assert hydra is not None
        return hydra.config_loader.get_group_options(group)
