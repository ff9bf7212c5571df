"""The three games and their fluents against rbplatform's shared contracts."""

from __future__ import annotations

from typing import ClassVar

from rbplatform.testing import EnvContract, FluentsContract, TranslatorContract


class TestBreakoutEnv(EnvContract):
    plugin, env_id = "breakout", "breakout-3x3"
    options: ClassVar = {"max_steps": 8}  # short episodes: the rollouts exercise auto-resets
    fluents_plugin, atoms = "breakout", ("col_0", "col_2", "row_1")
    bad_options: ClassVar = {"features": "pixels?"}


class TestBreakoutFireEnv(EnvContract):
    plugin, env_id = "breakout", "breakout-2x4"
    options: ClassVar = {"fire": True, "features": "papers", "bricks": True, "max_steps": 6}
    fluents_plugin, atoms = "breakout", ("col_3", "row_0")


class TestSapientinoEnv(EnvContract):
    plugin, env_id = "sapientino", "sapientino"
    options: ClassVar = {"max_steps": 7}
    fluents_plugin, atoms = "sapientino", ("red", "bip", "repeat_bip")
    bad_options: ClassVar = {"start": [9, 9]}


class TestSapientinoDifferentialEnv(EnvContract):
    plugin, env_id = "sapientino", "sapientino-differential"
    options: ClassVar = {"max_steps": 7, "end_on_blank_bip": True}
    fluents_plugin, atoms = "sapientino", ("gray", "bip")


class TestCocktailEnv(EnvContract):
    plugin, env_id = "cocktail_party", "cocktail-party"
    options: ClassVar = {"max_steps": 9}
    fluents_plugin, atoms = "cocktail_party", ("minor_john", "drink_mary", "holding_coke")
    bad_options: ClassVar = {"minor_probability": 2}


class TestBreakoutFluents(FluentsContract):
    plugin, env_plugin, env_id = "breakout", "breakout", "breakout-3x3"
    env_options: ClassVar = {"max_steps": 20}


class TestSapientinoFluents(FluentsContract):
    plugin, env_plugin, env_id = "sapientino", "sapientino", "sapientino"
    env_options: ClassVar = {"max_steps": 15}


class TestCocktailFluents(FluentsContract):
    plugin, env_plugin, env_id = "cocktail_party", "cocktail_party", "cocktail-party"
    env_options: ClassVar = {"max_steps": 15}


class TestGamesTranslatorOnBreakout(TranslatorContract):
    plugin, fluents = "games", "breakout"
    sentences = (
        (
            "clear the 3 columns from left to right",
            "<(!col_0&!col_1&!col_2)*;(col_0&!col_1&!col_2);(col_0&!col_1&!col_2)*;(col_0&col_1&!col_2);"
            "(col_0&col_1&!col_2)*;(col_0&col_1&col_2)>true",  # the papers' formula (l_i = col_i)
        ),
        (
            "Remove the two rows from bottom to top.",
            "<(!row_0&!row_1)*;(!row_0&row_1);(!row_0&row_1)*;(row_0&row_1)>true",
        ),
        ("break the four columns from right to left", None),
    )
    untranslatable = (
        "clear the columns from left to right",
        "clear the 3 columns from top to bottom",
        "clear the 9 columns from left to right",
        "bip on red",
    )


class TestGamesTranslatorOnSapientino(TranslatorContract):
    plugin, fluents = "games", "sapientino"
    sentences = (
        ("bip on red, then green, and nowhere else", "<(!bip)*; red & bip; (!bip)*; green & bip>true"),
        (
            "beep on red, green and blue in this order",
            "<true*; red & bip; true*; green & bip; true*; blue & bip>true",
        ),
        (
            "bip twice on each of red and gray, never twice on the same cell",
            "<true*; red & bip & !repeat_bip; true*; red & bip & !repeat_bip; "
            "true*; gray & bip & !repeat_bip; true*; gray & bip & !repeat_bip>true",
        ),
    )
    untranslatable = ("bip on red, then mauve", "bip on", "clear the 3 columns from left to right")


class TestGamesTranslatorOnCocktailParty(TranslatorContract):
    plugin, fluents = "games", "cocktail_party"
    sentences = (
        (
            "never serve alcohol to a minor",
            "G !(minor_john & alcohol_john) & G !(minor_mary & alcohol_mary)",
        ),
        ("serve exactly one drink and one snack to every person, and never give beer to minors", None),
    )
    untranslatable = ("serve one drink to every person and dance", "serve the cake")
