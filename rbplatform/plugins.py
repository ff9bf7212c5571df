"""Entry-point plugin registry.

Translators, fluent extractors, bolts, environments, agents, learners and packages of Hydra configs are
found through package metadata (``importlib.metadata`` entry points), the way MLflow finds its plugins:
built-ins register exactly like a third-party distribution would, and one plugin that fails to import
never hides the others. A ``configs`` entry point names a package (``rbp_example.conf``), which loading
imports; what ``rbp-train`` does with it is in :mod:`rbplatform.train.configs`.

>>> from rbplatform import plugins
>>> "corridor" in plugins.names("envs")       # the template plugin, rbp-example, when it is installed
True
>>> plugins.describe("envs", "corridor").distribution
'rbp-example'
>>> make_corridor = plugins.load("envs", "corridor")
"""

from __future__ import annotations

import difflib
import importlib.metadata as md
import inspect
from dataclasses import dataclass
from functools import cache
from typing import Any

from rbplatform.errors import RbpError

PREFIX = "rbplatform."
GROUPS: tuple[str, ...] = ("translators", "fluents", "bolts", "envs", "agents", "configs", "learners")


class PluginError(RbpError):
    """A plugin could not be found or loaded."""


@dataclass(frozen=True)
class PluginInfo:
    """What the registry knows about one entry point."""

    group: str
    name: str
    distribution: str
    version: str
    value: str
    status: str = "ok"
    doc: str = ""

    def as_dict(self) -> dict[str, str]:
        """The JSON form used by ``rbp plugins --json``."""
        return {
            "group": self.group,
            "name": self.name,
            "distribution": self.distribution,
            "version": self.version,
            "status": self.status,
        }


def _group_key(group: str) -> str:
    short = group.removeprefix(PREFIX)
    if short not in GROUPS:
        raise PluginError(f"unknown plugin group {group!r}; the groups are: {', '.join(GROUPS)}")
    return PREFIX + short


def _entry_points(group: str) -> list[md.EntryPoint]:
    seen: dict[tuple[str, str], md.EntryPoint] = {}
    for ep in md.entry_points(group=_group_key(group)):
        dist = ep.dist.name if ep.dist is not None else "<unknown>"
        seen.setdefault((ep.name, dist), ep)  # one distribution found twice on sys.path is not a clash
    return list(seen.values())


def _dist(ep: md.EntryPoint) -> tuple[str, str]:
    if ep.dist is None:
        return "<unknown>", "?"
    return ep.dist.name, ep.dist.version


def _clashes(eps: list[md.EntryPoint]) -> dict[str, list[str]]:
    owners: dict[str, list[str]] = {}
    for ep in eps:
        owners.setdefault(ep.name, []).append(_dist(ep)[0])
    return {name: sorted(dists) for name, dists in owners.items() if len(dists) > 1}


def _first_doc_line(obj: Any) -> str:
    doc = getattr(obj, "__doc__", None) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


@cache
def _load_entry_point(group: str, name: str, distribution: str) -> Any:
    for ep in _entry_points(group):
        if ep.name == name and _dist(ep)[0] == distribution:
            try:
                return ep.load()
            except Exception as exc:  # any import-time failure of third-party code
                raise PluginError(
                    f"plugin {name!r} in group {_group_key(group)!r} (entry point {ep.value!r} of "
                    f"distribution {distribution!r}) failed to load: {type(exc).__name__}: {exc}"
                ) from exc
    raise PluginError(f"no entry point {name!r} of {distribution!r} in group {_group_key(group)!r}")


def names(group: str) -> list[str]:
    """The names registered in ``group``, sorted, without importing anything."""
    return sorted({ep.name for ep in _entry_points(group)})


def available(group: str, *, check: bool = True) -> list[PluginInfo]:
    """Every plugin of ``group``; with ``check`` each one is imported and a failure shows as its status."""
    eps = _entry_points(group)
    clashes = _clashes(eps)
    infos = []
    for ep in sorted(eps, key=lambda e: (e.name, _dist(e)[0])):
        dist, ver = _dist(ep)
        status, doc = "ok", ""
        if ep.name in clashes:
            others = [d for d in clashes[ep.name] if d != dist]
            status = f"broken: name {ep.name!r} is also registered by {', '.join(others)}"
        elif check:
            try:
                doc = _first_doc_line(_load_entry_point(group, ep.name, dist))
            except PluginError as exc:
                cause = exc.__cause__
                status = f"broken: {type(cause).__name__}: {cause}" if cause else f"broken: {exc}"
        infos.append(PluginInfo(_group_key(group), ep.name, dist, ver, ep.value, status, doc))
    return infos


def _entry(group: str, name: str) -> md.EntryPoint:
    eps = _entry_points(group)
    matching = [ep for ep in eps if ep.name == name]
    if not matching:
        known = sorted({ep.name for ep in eps})
        close = difflib.get_close_matches(name, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        listing = ", ".join(known) if known else "none are installed"
        raise PluginError(
            f"no plugin named {name!r} in group {_group_key(group)!r}{hint} (available: {listing})"
        )
    if len(matching) > 1:
        dists = " and ".join(sorted(_dist(ep)[0] for ep in matching))
        raise PluginError(
            f"plugin name {name!r} in group {_group_key(group)!r} is registered by both {dists}; "
            "uninstall one of them or rename its entry point"
        )
    return matching[0]


def load(group: str, name: str) -> Any:
    """The object registered as ``name`` in ``group`` (imported once per process)."""
    ep = _entry(group, name)
    return _load_entry_point(group, name, _dist(ep)[0])


def build(group: str, name: str, options: dict[str, Any] | None = None) -> Any:
    """``load(group, name)(**options)``; options the factory does not take are one PluginError naming them
    and the ones it does take (not a TypeError from inside the plugin)."""
    factory = load(group, name)
    options = dict(options or {})
    try:
        inspect.signature(factory).bind(**options)
    except TypeError as exc:
        takes = [p for p in inspect.signature(factory).parameters if not p.startswith("_")]
        unknown = sorted(set(options) - set(takes)) or str(exc)
        raise PluginError(
            f"the {_group_key(group)} plugin {name!r} does not take the option(s) {unknown}; "
            f"it takes {', '.join(takes) or 'none'}"
        ) from None
    except ValueError:  # a factory without a signature (a builtin): let it check its own options
        pass
    try:
        return factory(**options)
    except RbpError:
        raise
    except (TypeError, ValueError) as exc:  # the factory's own complaint about its options
        raise PluginError(
            f"the {_group_key(group)} plugin {name!r} cannot be built with the options {options}: {exc}"
        ) from None


def describe(group: str, name: str) -> PluginInfo:
    """Distribution, version, entry-point value and one-line doc of one plugin."""
    ep = _entry(group, name)
    dist, ver = _dist(ep)
    obj = load(group, name)
    return PluginInfo(_group_key(group), name, dist, ver, ep.value, "ok", _first_doc_line(obj))
