"""Missions as token ids against one fixed vocabulary.

The vocabulary is the Baby Language's every word (all that minigrid's BabyAI levels can say) followed by the
words of minigrid's other missions; it never grows, so a policy trained on one level reads another's
missions with the same ids. Words are lower-case letter runs (punctuation is dropped, as BabyAI's own
tokenizer does); id 0 is padding and id 1 stands for any word outside the vocabulary.

>>> tokenize("go to the red ball, then open a door", 12).tolist()
[2, 3, 4, 23, 29, 12, 8, 5, 32, 0, 0, 0]
"""

from __future__ import annotations

import re

import numpy as np

from rbplatform.errors import RbpError

PAD, UNK = 0, 1

BABY_LANGUAGE = (
    # verbs and function words of the instructions (minigrid.envs.babyai.core.verifier)
    *("go", "to", "the", "a", "pick", "up", "open", "put", "next", "and", "then", "after", "you"),
    # locations: "in front of you", "behind you", "on your left", "on your right"
    *("in", "front", "of", "behind", "on", "your", "left", "right"),
    # colours (minigrid.core.constants.COLOR_NAMES) and object types ("object" is an untyped description)
    *("red", "green", "blue", "purple", "yellow", "grey"),
    *("ball", "box", "key", "door", "object"),
)
OTHER_MINIGRID = (
    *("get", "goal", "square", "avoid", "lava", "find", "opening", "reach", "traverse", "rooms", "room"),
    *("use", "matching", "at", "end", "hallway", "near", "fetch", "must", "from", "unlock"),
)
WORDS: tuple[str, ...] = ("<pad>", "<unk>", *BABY_LANGUAGE, *OTHER_MINIGRID)
WORD_IDS: dict[str, int] = {w: i for i, w in enumerate(WORDS)}
VOCAB_SIZE = len(WORDS)

# The longest Baby Language mission: four clauses "put a <colour> <type> in front of you next to a ..."
# (15 words each) joined as "... and ... after you ... and ..." (64 words).
MAX_MISSION_TOKENS = 64

_WORD_RE = re.compile(r"[a-z]+")
_cache: dict[tuple[str, int], np.ndarray] = {}


def tokenize(mission: str, length: int = MAX_MISSION_TOKENS) -> np.ndarray:
    """The int64 ids of ``mission``'s words, padded with 0 to ``length``.

    Raises :class:`RbpError` if the mission has more than ``length`` words.
    """
    key = (mission, length)
    ids = _cache.get(key)
    if ids is None:
        words = _WORD_RE.findall(mission.lower())
        if len(words) > length:
            raise RbpError(
                f"mission {mission!r} has {len(words)} words, more than max_mission_tokens={length}; "
                "pass a larger max_mission_tokens to make()"
            )
        ids = np.zeros(length, dtype=np.int64)
        ids[: len(words)] = [WORD_IDS.get(w, UNK) for w in words]
        ids.setflags(write=False)
        if len(_cache) < 100_000:
            _cache[key] = ids
    return ids


def detokenize(ids) -> str:
    """The words of a row of ids (padding dropped), for logs and debugging."""
    return " ".join(WORDS[int(i)] for i in ids if int(i) != PAD)
