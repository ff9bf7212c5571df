"""The template plugin against the shared contracts of ``rbplatform.testing``: copy this module too."""

from __future__ import annotations

from typing import ClassVar

from rbplatform.testing import EnvContract, FluentsContract, TranslatorContract


class TestCorridorEnv(EnvContract):
    plugin = "corridor"
    env_id = "corridor-6"
    options: ClassVar = {"max_steps": 8}  # episodes end within the rollouts: auto-resets are exercised
    fluents_plugin = "corridor"
    atoms = ("at_red", "at_blue", "at_end")


class TestCorridorFluents(FluentsContract):
    plugin = "corridor"
    env_plugin = "corridor"
    env_id = "corridor-4"
    env_options: ClassVar = {"max_steps": 6}


class TestSequenceTranslator(TranslatorContract):
    plugin = "sequence"
    fluents = "corridor"
    sentences = (
        ("visit the red cell, then the blue cell", "F(at_red & F at_blue)"),
        ("Reach red then blue.", "F(at_red & F at_blue)"),
        ("go to the end", "F at_end"),
        (
            "visit the green cell, then the yellow cell, then the exit",
            "F(at_green & F(at_yellow & F at_end))",
        ),
    )
    untranslatable = ("visit the red cell, then the moon", "Fly to the Moon", "visit the red cell, then ")
