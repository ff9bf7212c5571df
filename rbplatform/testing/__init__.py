"""Contract test suites that a plugin's own tests subclass, as Hydra's ``launcher_common_tests`` do.

Each contract is a class of pytest tests parametrised by class attributes; a plugin's test module subclasses
it under a ``Test…`` name, sets the attributes, and pytest runs every contract point against the plugin *as
installed*: everything is loaded through the registry (:func:`rbplatform.plugins.load`), exactly as
rbplatform loads it.

>>> from rbplatform.testing import EnvContract
>>> class TestMyEnv(EnvContract):
...     plugin, env_id = "my_env", "my-level-v0"
...     fluents_plugin, atoms = "my_fluents", ("at_goal",)

- :class:`EnvContract` — a ``rbplatform.envs`` factory: torchrl's ``check_env_specs``, the keys, dtypes and
  shapes of the contract, partial resets, seeding, errors, and the optional ``render_frames`` and
  ``describe_missions`` hooks;
- :class:`FluentsContract` — a ``rbplatform.fluents`` factory: its vocabulary, grounding exactly the atoms
  asked for, unknown atoms, extractors driven by a real environment, the optional ``can_satisfy`` hook;
- :class:`TranslatorContract` — a ``rbplatform.translators`` factory: gold sentences, refused sentences and
  junk answer with a :class:`~rbplatform.translate.Translation` or a
  :class:`~rbplatform.translate.TranslationError` and nothing else.

This package imports pytest: import it from tests only (rbplatform itself never does).
"""

from __future__ import annotations

from rbplatform.testing.common import Contract, first_difference, random_actions, rollout
from rbplatform.testing.env import EnvContract
from rbplatform.testing.fluents import FluentsContract, misspelling, sample_atoms
from rbplatform.testing.translators import JUNK, TranslatorContract

__all__ = [
    "JUNK",
    "Contract",
    "EnvContract",
    "FluentsContract",
    "TranslatorContract",
    "first_difference",
    "misspelling",
    "random_actions",
    "rollout",
    "sample_atoms",
]
