"""Bolts from the config: English sentences translated at start-up, or formulas, compiled to DFAs.

``bolt.specs`` lists the bolts; each has a ``name`` and either ``sentence`` / ``sentences`` (translated by
the ``translator`` plugin into formulas over the ``fluents`` plugin's vocabulary) or ``formula`` /
``formulas``; ``reward`` is one number or one per rule. The bolt-level keys (``reward_mode``, ``reward``,
``violation``, ``terminate_on_violation``, ``shaping_base``) are defaults every spec may override.
``reading: N`` picks the N-th reading (best first) of an ambiguous sentence.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from rbplatform import plugins
from rbplatform.errors import RbpError
from rbplatform.train.config import ConfigError

SPEC_KEYS = {
    "name",
    "sentence",
    "sentences",
    "formula",
    "formulas",
    "reward",
    "reading",
    "reward_mode",
    "violation",
    "terminate_on_violation",
    "shaping_base",
}
DEFAULT_KEYS = ("reward_mode", "reward", "violation", "terminate_on_violation", "shaping_base")


@dataclass
class BoltSpec:
    """One configured bolt: what it was given (sentences or formulas), their translations, the bolt."""

    name: str
    bolt: Any
    sentences: tuple[str, ...] = ()
    translations: tuple[Any, ...] = ()
    readings: tuple[int, ...] = ()
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def atoms(self) -> tuple[str, ...]:
        return tuple(self.bolt.atoms)

    @property
    def formulas(self) -> tuple[str, ...]:
        return tuple(r.formula for r in self.bolt.rules)

    @property
    def sentence(self) -> str | None:
        return "; ".join(self.sentences) or None

    @property
    def formula(self) -> str:
        return " ; ".join(self.formulas)


def _texts(spec: Mapping[str, Any], one: str, many: str, where: str) -> list[str]:
    if one in spec and many in spec:
        raise ConfigError(f"{where}: give {one!r} or {many!r}, not both")
    value = spec.get(one, spec.get(many))
    if value is None:
        return []
    items = [value] if isinstance(value, str) else list(value)
    if not items or not all(isinstance(t, str) and t.strip() for t in items):
        raise ConfigError(f"{where}: {one}/{many} must be a non-empty string or list of strings")
    return items


def _rewards(value: Any, n: int, where: str) -> list[float]:
    values = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else [value] * n
    if len(values) != n:
        raise ConfigError(f"{where}: {n} rules but {len(values)} rewards")
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: reward {value!r} is not a number") from None


def build_bolts(cfg: Mapping[str, Any]) -> list[BoltSpec]:
    """Every bolt of ``cfg["bolt"]["specs"]``, translated and compiled (errors name the spec)."""
    bolt_cfg = cfg.get("bolt") or {}
    specs = bolt_cfg.get("specs") or []
    if not specs:
        return []
    fluents = cfg["fluents"]["plugin"]
    vocabulary = plugins.load("fluents", fluents).vocabulary()
    translator = None
    seen: set[str] = set()
    out = []
    for i, spec in enumerate(specs):
        where = f"bolt.specs[{i}]"
        if not isinstance(spec, Mapping):
            raise ConfigError(
                f"{where} must be a mapping with a name and a sentence or formula, got {spec!r}"
            )
        unknown = sorted(set(spec) - SPEC_KEYS)
        if unknown:
            raise ConfigError(f"{where}: unknown keys {unknown} (known: {sorted(SPEC_KEYS)})")
        name = spec.get("name")
        if not isinstance(name, str) or not name.isidentifier():
            raise ConfigError(f"{where}: 'name' must be an identifier (used in metric names), got {name!r}")
        if name in seen:
            raise ConfigError(f"{where}: two bolts are named {name!r}")
        seen.add(name)
        where = f"bolt {name!r} ({where})"
        sentences = _texts(spec, "sentence", "sentences", where)
        formulas = _texts(spec, "formula", "formulas", where)
        if bool(sentences) == bool(formulas):
            raise ConfigError(f"{where}: give either a sentence (English) or a formula")
        options = {k: spec.get(k, bolt_cfg.get(k)) for k in DEFAULT_KEYS}
        translations, readings = [], []
        if sentences:
            if translator is None:
                t_cfg = cfg["translator"]
                translator = plugins.load("translators", t_cfg["plugin"])(**(t_cfg.get("options") or {}))
            reading = int(spec.get("reading", 0))
            for text in sentences:
                translation = translator.translate(text, vocabulary)
                if not 0 <= reading < len(translation.readings):
                    raise ConfigError(
                        f"{where}: reading {reading} asked, but {text!r} has {len(translation.readings)} "
                        f"reading(s): {[str(r.formula) for r in translation.readings]}"
                    )
                translations.append(translation)
                readings.append(reading)
            formulas = [str(t.readings[r].formula) for t, r in zip(translations, readings, strict=True)]
        rewards = _rewards(options.pop("reward"), len(formulas), where)
        try:
            bolt = plugins.load("bolts", "formula")(
                rules=list(zip(formulas, rewards, strict=True)),
                fluents=fluents,
                mode=options.pop("reward_mode"),
                gamma=float(cfg["algo"]["gamma"]),
                name=name,
                **{k: v for k, v in options.items() if v is not None},
            )
        except RbpError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        out.append(
            BoltSpec(
                name,
                bolt,
                tuple(sentences),
                tuple(translations),
                tuple(readings),
                {k: spec.get(k, bolt_cfg.get(k)) for k in DEFAULT_KEYS},
            )
        )
    return out
