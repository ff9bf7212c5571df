"""The fuzz tests feed generated text and formula trees to the parser, the compiler, the translators and the
streaming commands, and check that every input gets a result or the component's clean error (an
:class:`~rbplatform.errors.RbpError` whose message says what was wrong and where) within a bounded time —
never another exception, a traceback or a hang. They are sized to add about half a minute to the test run on
two shared cores (``fuzzing.fuzz_settings``).
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def babyai():
    """The BabyAI fluents' vocabulary, the domain every translator is fuzzed in."""
    from rbplatform import plugins

    return plugins.load("fluents", "babyai").vocabulary()
