"""Finding and loading the stanza models, offline, once per process.

Models are looked up in this order: an explicit directory (the translator's ``model_dir`` option), the
environment variable ``RBP_STANZA_DIR``, then stanza's own resources directory (``stanza.download("en")`` puts
the official English models there on a machine with internet).
"""

from __future__ import annotations

import logging
import os
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rbplatform.errors import RbpError

ENV_VAR = "RBP_STANZA_DIR"
PROCESSORS = ("tokenize", "mwt", "pos", "lemma", "depparse")

# Each processor's file in a directory of offline-trained models, best first (see scripts/train_stanza.py).
MODEL_FILES: dict[str, tuple[str, ...]] = {
    "tokenize": ("en_ewt_small_tokenizer.pt", "en_ewt_tokenizer.pt"),
    "mwt": ("en_ewt_small_mwt_expander.pt", "en_ewt_dict_mwt_expander.pt", "en_ewt_mwt_expander.pt"),
    "pos": ("en_ewt_small_tagger.pt", "en_ewt_tagger.pt"),
    "lemma": ("en_ewt_small_lemmatizer.pt", "en_ewt_dict_lemmatizer.pt", "en_ewt_lemmatizer.pt"),
    "depparse": ("en_ewt_small_parser.pt", "en_ewt_parser.pt"),
}

HOW_TO_GET = f"""How to get them:
  * on a machine with internet: python -c "import stanza; stanza.download('en')"  (official models), or
  * offline, from the Universal Dependencies English-EWT treebank (CC BY-SA 4.0):
      python plugins/rbp-nlp/scripts/train_stanza.py --ud-dir DIR_WITH_UD_English-EWT --out MODEL_DIR
    then point the translator at MODEL_DIR: export {ENV_VAR}=MODEL_DIR (or the option model_dir=MODEL_DIR).
A model directory holds {", ".join(f[0] for f in MODEL_FILES.values())}."""


class MissingModelsError(RbpError):
    """No stanza models where the translator looked; the message says where it looked and how to get them."""


@dataclass(frozen=True)
class ModelSource:
    """Where the models come from: a directory of ``.pt`` files, or stanza's resources directory."""

    kind: str  # "dir" (explicit or RBP_STANZA_DIR) or "stanza" (stanza's resources)
    path: Path
    origin: str  # how it was chosen, for messages
    files: tuple[tuple[str, Path], ...] = ()


def _model_files(directory: Path) -> dict[str, Path] | list[str]:
    """The file per processor in ``directory``, or the processors that have none."""
    found, missing = {}, []
    for proc, names in MODEL_FILES.items():
        hit = next((directory / n for n in names if (directory / n).is_file()), None)
        if hit is None:
            missing.append(proc)
        else:
            found[proc] = hit
    return missing or found


def _from_dir(directory: Path, origin: str) -> ModelSource:
    if not directory.is_dir():
        raise MissingModelsError(
            f"stanza model directory {directory} ({origin}) does not exist.\n{HOW_TO_GET}"
        )
    files = _model_files(directory)
    if isinstance(files, list):
        raise MissingModelsError(
            f"stanza model directory {directory} ({origin}) has no model for: {', '.join(files)}.\n"
            + HOW_TO_GET
        )
    return ModelSource("dir", directory, origin, tuple(sorted(files.items())))


def _stanza_resources_dir() -> Path:
    try:
        from stanza.resources.common import DEFAULT_MODEL_DIR
    except ImportError:  # pragma: no cover - stanza is a dependency
        DEFAULT_MODEL_DIR = str(Path.home() / "stanza_resources")
    return Path(os.environ.get("STANZA_RESOURCES_DIR", DEFAULT_MODEL_DIR))


def resolve(model_dir: str | os.PathLike[str] | None = None) -> ModelSource:
    """The models to load: ``model_dir``, else ``$RBP_STANZA_DIR``, else stanza's resources; or an error."""
    if model_dir is not None:
        return _from_dir(Path(model_dir).expanduser(), "the model_dir option")
    env = os.environ.get(ENV_VAR)
    if env:
        return _from_dir(Path(env).expanduser(), f"${ENV_VAR}")
    resources = _stanza_resources_dir()
    english = resources / "en"
    if (resources / "resources.json").is_file() and all((english / p).is_dir() for p in PROCESSORS):
        return ModelSource("stanza", resources, "stanza's resources directory")
    raise MissingModelsError(
        "no stanza English models found: no model_dir option, "
        f"${ENV_VAR} is not set, and stanza's resources directory {resources} has no English "
        f"{'/'.join(PROCESSORS)} models.\n{HOW_TO_GET}"
    )


@dataclass
class LoadedPipeline:
    """A stanza pipeline with where it came from and how long it took to load."""

    pipeline: Any
    source: ModelSource
    load_seconds: float


_CACHE: dict[tuple[str, str], LoadedPipeline] = {}
_LOCK = threading.Lock()


def _build(source: ModelSource) -> Any:
    import stanza

    logging.getLogger("stanza").setLevel(logging.ERROR)
    common = {"lang": "en", "processors": ",".join(PROCESSORS), "use_gpu": False, "logging_level": "ERROR"}
    if source.kind == "stanza":
        return stanza.Pipeline(dir=str(source.path), download_method=None, **common)
    # stanza always reads <dir>/resources.json; an empty one lets it build the processors from the paths below
    # without any network access (see ../shared/models/stanza-en/README.md).
    resources = Path(tempfile.mkdtemp(prefix="rbp-stanza-"))
    (resources / "resources.json").write_text("{}")
    paths = {f"{proc}_model_path": str(path) for proc, path in source.files}
    return stanza.Pipeline(
        dir=str(resources), download_method=None, allow_unknown_language=True, **paths, **common
    )


def load(model_dir: str | os.PathLike[str] | None = None) -> LoadedPipeline:
    """The stanza pipeline for ``model_dir`` (see :func:`resolve`), built once per process and then shared."""
    source = resolve(model_dir)
    key = (source.kind, str(source.path.resolve()))
    with _LOCK:
        if key not in _CACHE:
            start = time.perf_counter()
            try:
                pipeline = _build(source)
            except Exception as exc:  # stanza raises many kinds for a bad or incompatible model file
                raise MissingModelsError(
                    f"stanza could not load the models in {source.path} ({source.origin}): "
                    f"{type(exc).__name__}: {exc}\n{HOW_TO_GET}"
                ) from exc
            _CACHE[key] = LoadedPipeline(pipeline, source, time.perf_counter() - start)
        return _CACHE[key]
