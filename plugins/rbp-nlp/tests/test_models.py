"""Where the stanza models come from, and what a user sees when they are missing (no model is loaded here)."""

from __future__ import annotations

from pathlib import Path

import pytest

from rbp_nlp import models
from rbp_nlp.models import ENV_VAR, MODEL_FILES, MissingModelsError, resolve


def _fake_models(directory: Path, skip: str | None = None) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    for proc, names in MODEL_FILES.items():
        if proc != skip:
            (directory / names[-1]).write_bytes(b"not a real model")
    return directory


def test_explicit_dir_wins_over_the_environment(tmp_path, monkeypatch):
    explicit = _fake_models(tmp_path / "explicit")
    monkeypatch.setenv(ENV_VAR, str(_fake_models(tmp_path / "env")))
    source = resolve(explicit)
    assert source.kind == "dir" and source.path == explicit and source.origin == "the model_dir option"
    assert dict(source.files)["depparse"] == explicit / MODEL_FILES["depparse"][-1]


def test_environment_variable_is_second(tmp_path, monkeypatch):
    env = _fake_models(tmp_path / "env")
    monkeypatch.setenv(ENV_VAR, str(env))
    source = resolve()
    assert source.path == env and source.origin == f"${ENV_VAR}"


def test_preferred_file_is_chosen_when_several_exist(tmp_path):
    d = _fake_models(tmp_path / "m")
    (d / "en_ewt_small_lemmatizer.pt").write_bytes(b"x")
    assert dict(resolve(d).files)["lemma"].name == "en_ewt_small_lemmatizer.pt"


def test_stanza_resources_are_last(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    resources = tmp_path / "stanza_resources"
    for proc in models.PROCESSORS:
        (resources / "en" / proc).mkdir(parents=True)
    (resources / "resources.json").write_text("{}")
    monkeypatch.setenv("STANZA_RESOURCES_DIR", str(resources))
    source = resolve()
    assert source.kind == "stanza" and source.path == resources


def test_no_models_anywhere_says_how_to_get_them(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setenv("STANZA_RESOURCES_DIR", str(tmp_path / "empty"))
    with pytest.raises(MissingModelsError) as err:
        resolve()
    message = str(err.value)
    assert f"${ENV_VAR} is not set" in message
    assert "stanza.download('en')" in message
    assert "scripts/train_stanza.py" in message
    assert f"export {ENV_VAR}=MODEL_DIR" in message


def test_missing_directory_and_missing_processor_are_named(tmp_path, monkeypatch):
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "nowhere"))
    with pytest.raises(MissingModelsError, match=r"nowhere \(\$RBP_STANZA_DIR\) does not exist"):
        resolve()
    partial = _fake_models(tmp_path / "partial", skip="depparse")
    with pytest.raises(MissingModelsError, match="has no model for: depparse"):
        resolve(partial)


def test_a_broken_model_file_is_a_clear_error(tmp_path):
    broken = _fake_models(tmp_path / "broken")
    with pytest.raises(MissingModelsError, match="stanza could not load the models in"):
        models.load(broken)


def test_the_translator_is_registered():
    from rbp_nlp.translator import NLPTranslator
    from rbplatform import plugins

    assert plugins.load("translators", "nlp") is NLPTranslator
    assert NLPTranslator.name == "nlp"
