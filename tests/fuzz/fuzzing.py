"""Helpers of the fuzz tests: bounded settings, a CPU-time bound per call, each translator loaded once."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

SHARED_MODELS = Path(__file__).resolve().parents[2] / ".." / "shared" / "models" / "stanza-en"


# more examples for a deeper run by hand: RBP_FUZZ_SCALE=20 pytest tests/fuzz
SCALE = float(os.environ.get("RBP_FUZZ_SCALE", "1"))


def fuzz_settings(max_examples: int, deadline_ms: int = 10_000) -> settings:
    """Few examples (times ``$RBP_FUZZ_SCALE``), a generous deadline (other processes share the cores), and no
    slow-data health checks."""
    return settings(
        max_examples=max(1, round(max_examples * SCALE)),
        deadline=deadline_ms,
        # the CLI tests reuse monkeypatch and capsys across examples on purpose (each example resets them)
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.function_scoped_fixture,
        ],
    )


def cpu_bounded(seconds: float, fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)``, asserting that it took under ``seconds`` of this process's CPU time (not wall time: the
    machine's other jobs must not fail the test). An exception propagates, with the same check."""
    start = time.process_time()
    try:
        return fn(*args)
    finally:
        used = time.process_time() - start
        assert used < seconds, f"{getattr(fn, '__qualname__', fn)}{args!r:.200} took {used:.1f} s of CPU"


def stanza_dir() -> Path | None:
    """The stanza models the nlp translator needs: ``$RBP_STANZA_DIR`` or the shared checkout's copy."""
    env = os.environ.get("RBP_STANZA_DIR")
    if env:
        return Path(env)
    return SHARED_MODELS.resolve() if SHARED_MODELS.is_dir() else None


# the formula language's tokens (docs/logic.md), near misses of them and characters it has no use for
TOKENS = (
    *("!", "~", "&", "|", "->", "<->", "X", "WX", "F", "G", "U", "R", "(", ")", "<", ">", "[", "]"),
    *(";", "+", "*", "?", "true", "false", "last", "end", "a", "b", "c", "at_red_ball", "p1", "x_2"),
    *("W", "M", "<-", "=>", "&&", "||", "-", "=", "A", "1", "_a", "Xa", "GFa", "aUb", "<>", "[]"),
    *(" ", "  ", "\t", "\n", "\r", "\x00", "\x0b", "\u2028", "\ufeff", "é", "İ", "ß", "𝔸", "🙂", "\udcff"),
)

# Baby Language words and phrases, the other translators' connectives, and things no grammar expects
PHRASES = (
    *("go to", "pick up", "open", "put", "next to", "the", "a", "an", "red", "green", "blue", "purple"),
    *("yellow", "grey", "ball", "box", "key", "door", "object", "on your left", "on your right"),
    *("in front of you", "behind you", "and", "and then", ", then", "then", "after you", "before", "until"),
    *("while", "unless", "without", "whenever", "never", "do not", "don't", "avoid", "immediately", "first"),
    *("it", "them", "that", "at least", "at most", "exactly", "twice", "3 times", "0 times", "² times"),
    *("99999999 times", "keep", "drop", "carrying", "either", "or", "not", "only after", "in any order"),
    *("no", "every", "any", "all", "both", "none", "some", "again", "leave", "stay", "hold", "there", "here"),
    *(",", ".", ";", "!", "?", "'", '"', "-", "(", ")", "&", "|", "->", "F", "G", "X", "U", "42", "-1"),
    *("é", "日本", "🙂", "İ", "ß", "\t", "\u00a0", "\u2028", "\x00", "\udcff", "GO", "Red", "BALL"),
    "is open",
)
SENTENCES = (
    "go to the red ball",
    "pick up a key and go to a box, then open a door",
    "put the ball on your left next to the grey box after you open the door",
    "go to a box and immediately open it",
    "pick up a key and keep it until you reach a box, then drop it",
    "never go to the red ball",
)

_TRANSLATORS: dict[str, Any] = {}


def load_translator(name: str):
    """The installed translator plugin ``name``, one instance per session (the nlp one loads stanza)."""
    if name not in _TRANSLATORS:
        from rbplatform import plugins

        options: dict[str, Any] = {}
        if name == "nlp":
            directory = stanza_dir()
            if directory is None:
                pytest.skip("no stanza models: set RBP_STANZA_DIR (the Makefile points it at ../shared/...)")
            options["model_dir"] = directory
        translator = plugins.load("translators", name)(**options)
        if hasattr(translator, "load"):
            translator.load()
        _TRANSLATORS[name] = translator
    return _TRANSLATORS[name]
