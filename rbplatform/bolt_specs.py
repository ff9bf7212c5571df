"""Bolts from configuration: the one way from a spec — English sentences or formulas — to a :class:`Bolt`.

``bolt.specs`` lists the bolts; each is a mapping with a ``name`` (used in metric names) and what the bolt
plugin that builds it reads. The plugin is the spec's ``plugin`` or the bolt config's ``plugin`` (default
``rules``): an entry point of ``rbplatform.bolts`` called as ``factory(spec, context) -> Bolt``, where
``context`` (:class:`BoltContext`) gives the fluents plugin, the discount and a translator built on first
use. The bolt config's reward keys (:data:`DEFAULT_KEYS`) are defaults every spec may override.

The built-in ``rules`` plugin (:func:`rules_bolt`) reads ``sentence`` / ``sentences`` (translated by the
configured translator into formulas over the fluents plugin's vocabulary), ``formula`` / ``formulas`` or
``dfa`` / ``dfas`` (DFA JSON files, as ``rbp compile --format json`` and ``rbp learn-bolt`` write them; a
relative path is read from the directory the program was started in, ``pkg://PACKAGE/PATH`` from inside an
installed package), one rule each; ``reward`` (one
number, or one per rule), ``reading: N`` (the N-th reading, best first, of an ambiguous sentence) and the
reward keys.

>>> from rbplatform.bolt_specs import BoltContext, rules_bolt
>>> bolt = rules_bolt({"name": "b", "formula": "F(at_red & X at_green)", "reward_mode": "on_accept"},
...                   BoltContext(fluents=None))
>>> bolt.name, bolt.mode, bolt.rules[0].formula
('b', 'on_accept', 'F(at_red & X at_green)')
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rbplatform import plugins
from rbplatform.bolts import Bolt, Rule
from rbplatform.errors import BoltError, RbpError
from rbplatform.translate import Translation, Translator
from rbplatform.vocabulary import Vocabulary

DEFAULT_KEYS = ("reward_mode", "reward", "violation", "terminate_on_violation", "shaping_base")
RULES_KEYS = frozenset(
    {"name", "sentence", "sentences", "formula", "formulas", "dfa", "dfas", "reading", *DEFAULT_KEYS}
)
DEFAULT_PLUGIN = "rules"
# what an observed bolt (rbp-eval --observe) pays: nothing; it ends no episode
OBSERVED = {"reward": 0.0, "violation": 0.0, "terminate_on_violation": False, "reward_mode": "on_accept"}


@dataclass
class BoltContext:
    """What a bolt plugin may use besides its spec."""

    fluents: str | None  # the rbplatform.fluents plugin grounding the atoms
    gamma: float = 0.99  # the agent's discount (potential-based shaping must use it)
    make_translator: Callable[[], Translator] | None = None
    _translator: Translator | None = field(default=None, init=False, repr=False)

    def vocabulary(self) -> Vocabulary:
        if self.fluents is None:
            raise BoltError("no fluents plugin is configured, so there is no vocabulary to translate into")
        return plugins.load("fluents", self.fluents).vocabulary()

    def translate(self, text: str) -> Translation:
        """``text`` translated over the fluents plugin's vocabulary by the configured translator."""
        if self._translator is None:
            if self.make_translator is None:
                raise BoltError("no translator is configured to read English bolts")
            self._translator = self.make_translator()
        return self._translator.translate(text, self.vocabulary())


def _texts(spec: Mapping[str, Any], one: str, many: str) -> list[str]:
    if one in spec and many in spec:
        raise BoltError(f"give {one!r} or {many!r}, not both")
    value = spec.get(one, spec.get(many))
    if value is None:
        return []
    items = [value] if isinstance(value, str) else list(value) if isinstance(value, Sequence) else [value]
    if not items or not all(isinstance(t, str) and t.strip() for t in items):
        raise BoltError(f"{one}/{many} must be a non-empty string or list of strings, got {value!r}")
    return items


def _rewards(value: Any, n: int) -> list[float]:
    values = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else [value] * n
    if len(values) != n:
        raise BoltError(f"{n} rules but {len(values)} rewards")
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        raise BoltError(f"reward {value!r} is not a number") from None


def _reading(spec: Mapping[str, Any]) -> int:
    reading = spec.get("reading", 0)
    if isinstance(reading, bool) or not isinstance(reading, int) or reading < 0:
        raise BoltError(f"reading must be a whole number >= 0 (0 is the best reading), got {reading!r}")
    return reading


def rules_bolt(spec: Mapping[str, Any], context: BoltContext) -> Bolt:
    """The ``rules`` bolt plugin: one rule per sentence (translated) or formula of ``spec``."""
    unknown = sorted(set(spec) - RULES_KEYS)
    if unknown:
        raise BoltError(f"unknown keys {unknown} (known: {sorted(RULES_KEYS)})")
    sentences = _texts(spec, "sentence", "sentences")
    formulas = _texts(spec, "formula", "formulas")
    files = _texts(spec, "dfa", "dfas")
    if sum(map(bool, (sentences, formulas, files))) != 1:
        raise BoltError("give either a sentence (English) or a formula, or a dfa (a DFA JSON file)")
    rewards = _rewards(spec.get("reward", 1.0), len(sentences or formulas or files))
    if files:
        rules = [_dfa_rule(f, r) for f, r in zip(files, rewards, strict=True)]
    elif sentences:
        reading = _reading(spec)
        rules = []
        for text, reward in zip(sentences, rewards, strict=True):
            translation = context.translate(text)
            if reading >= len(translation.readings):
                readings = [str(r.formula) for r in translation.readings]
                raise BoltError(
                    f"reading {reading} asked, but {text!r} has {len(readings)} reading(s): {readings}"
                )
            rules.append(Rule.translated(translation, reward, reading, f"sentence {text!r}"))
    else:
        rules = [Rule.make((f, r), f"formula {f!r}") for f, r in zip(formulas, rewards, strict=True)]
    options = {
        k: spec[k] for k in ("violation", "terminate_on_violation", "shaping_base") if spec.get(k) is not None
    }
    return Bolt(
        rules,
        fluents=context.fluents,
        mode=spec.get("reward_mode") or "terminal",
        gamma=context.gamma,
        name=spec.get("name", "bolt"),
        **options,
    )


def _dfa_rule(text: str, reward: float) -> Rule:
    """The rule of a DFA file; a relative path is read from the directory the program started in, and
    ``pkg://PACKAGE/PATH`` from an installed package (a plugin shipping a learned bolt)."""
    from rbplatform.logic import load_dfa

    if text.startswith(PACKAGE_PREFIX):
        path = package_file(text)
    else:
        path = Path(text).expanduser()
        if not path.is_absolute():
            path = start_directory() / path
    return Rule(
        f"<dfa from {path.name}>",
        reward,
        load_dfa(path),
        source=text if text.startswith(PACKAGE_PREFIX) else str(path),
    )


PACKAGE_PREFIX = "pkg://"


def package_file(text: str) -> Path:
    """The file ``pkg://PACKAGE/PATH`` names inside an installed (importable) package."""
    import importlib.resources

    package, _, inside = text.removeprefix(PACKAGE_PREFIX).partition("/")
    if not package or not inside:
        raise BoltError(
            f"{text!r}: a package file is pkg://PACKAGE/PATH, e.g. pkg://rbp_learn/data/bolt.json"
        )
    try:
        root = importlib.resources.files(package)
    except ModuleNotFoundError:
        raise BoltError(f"{text!r}: no installed package {package!r}") from None
    return Path(str(root.joinpath(inside)))


def start_directory() -> Path:
    """Where the program was started: Hydra's original working directory when Hydra runs the job (it
    moves into the run's folder when ``hydra.job.chdir`` is true; rbplatform's config sets it false)."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.utils import get_original_cwd

        if HydraConfig.initialized():
            return Path(get_original_cwd())
    except (ImportError, ValueError):
        pass
    return Path.cwd()


def build_bolts(
    bolt_config: Mapping[str, Any], context: BoltContext, where: str = "bolt.specs"
) -> list[Bolt]:
    """Every bolt of ``bolt_config["specs"]``, built by its plugin with the config's defaults.

    Errors name the spec (``bolt 'b' (bolt.specs[0]): ...``).
    """
    specs = bolt_config.get("specs") or []
    if not isinstance(specs, Sequence) or isinstance(specs, str):
        raise BoltError(f"{where} must be a list of bolt specs, got {specs!r}")
    defaults = {k: bolt_config[k] for k in DEFAULT_KEYS if bolt_config.get(k) is not None}
    default_plugin = bolt_config.get("plugin") or DEFAULT_PLUGIN
    seen: set[str] = set()
    bolts = []
    for i, spec in enumerate(specs):
        here = f"{where}[{i}]"
        if not isinstance(spec, Mapping):
            raise BoltError(f"{here} must be a mapping with a name and a sentence or formula, got {spec!r}")
        name = spec.get("name")
        if not isinstance(name, str) or not name.isidentifier():
            raise BoltError(f"{here}: 'name' must be an identifier (used in metric names), got {name!r}")
        if name in seen:
            raise BoltError(f"{here}: two bolts are named {name!r}")
        seen.add(name)
        here = f"bolt {name!r} ({here})"
        spec = {**defaults, **spec}
        plugin = spec.pop("plugin", default_plugin)
        try:
            bolt = plugins.load("bolts", plugin)(spec, context)
        except RbpError as exc:
            raise BoltError(f"{here}: {exc}") from None
        if not isinstance(bolt, Bolt):
            raise BoltError(f"{here}: bolt plugin {plugin!r} returned {type(bolt).__name__}, not a Bolt")
        bolts.append(bolt)
    return bolts


def observed(specs: Sequence[Any]) -> list[dict[str, Any]]:
    """``specs`` as bolts only observed, paying nothing and ending no episode (``rbp-eval --observe``)."""
    out = []
    for i, spec in enumerate(specs, 1):
        if not isinstance(spec, Mapping):
            raise BoltError(
                f"observed bolt #{i}: a spec is a mapping (name, sentence or formula), got {spec!r}"
            )
        paying = sorted(set(spec) & set(DEFAULT_KEYS))
        if paying:
            raise BoltError(
                f"observed bolt {spec.get('name', f'#{i}')!r}: an observed bolt pays nothing and ends no "
                f"episode, so {paying} cannot be set"
            )
        out.append({**spec, **OBSERVED})
    return out
