"""One stanza pipeline per test session: loading takes seconds, translating a sentence milliseconds."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

torch.set_num_threads(1)  # one thread per process: two threads on two shared cores are slower

SHARED = Path(__file__).resolve().parents[3] / ".." / "shared"
SHARED_MODELS = SHARED / "models" / "stanza-en"


def model_dir() -> Path | None:
    env = os.environ.get("RBP_STANZA_DIR")
    if env:
        return Path(env)
    return SHARED_MODELS.resolve() if SHARED_MODELS.is_dir() else None


@pytest.fixture(scope="session")
def translator():
    from rbp_nlp.translator import NLPTranslator

    directory = model_dir()
    if directory is None:
        pytest.skip(
            "no stanza models: set RBP_STANZA_DIR (the Makefile points it at ../shared/models/stanza-en)"
        )
    t = NLPTranslator(model_dir=directory)
    t.load()
    return t


@pytest.fixture(scope="session")
def rooms():
    from rbplatform.vocabulary import Vocabulary

    return Vocabulary.from_mapping(
        {
            "red_room": "red room",
            "blue_room": "blue room",
            "green_room": "green room",
            "yellow_room": "yellow room",
            "blue_room_with_chair": "blue room with chair",
            "landmark_1": ["landmark 1", "first landmark"],
            "first_floor": "first floor",
        },
        name="rooms",
    )


@pytest.fixture(scope="session")
def babyai():
    from rbp_babyai.vocabulary import VOCABULARY

    return VOCABULARY


@pytest.fixture(scope="session")
def cleanup() -> Path:
    """The CleanUp World sentences of ../shared/data/nl2ltl (the test skips where they are not beside us)."""
    path = SHARED / "data" / "nl2ltl" / "gopalan18_cleanup_human.jsonl"
    if not path.is_file():
        pytest.skip("../shared/data/nl2ltl is not beside the project")
    return path
