"""In-context examples retrieved by sentence similarity (LIMP's stage 1 shows the model the K nearest).

A pool is loaded from JSONL files of ``{"nl", "ltl" or "ltl_std", "id"?, "source"?}`` rows, or ``"babyai"``
for the shipped pool (``rbp_llm/data/babyai_pool.jsonl``, see ``data/POOL.md``). Its embeddings are computed
once and cached on disk under ``$RBP_CACHE_DIR/embeddings/`` (default ``~/.cache/rbplatform/embeddings/``),
in a file named by the sha256 of the encoder's id and the pool's texts.

>>> pool = ExamplePool.load(["babyai"])                           # doctest: +SKIP
>>> [e.ltl for e in pool.nearest("pick up the purple key", k=2)]   # doctest: +SKIP
['F picked_up_purple_key', 'F at_purple_key']
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import torch

from rbplatform.errors import RbpError

SHIPPED = {"babyai": "babyai_pool.jsonl"}
_MEMORY: dict[str, torch.Tensor] = {}  # cache key -> embeddings, for this process


class Encoder(Protocol):
    """What a pool needs of an encoder (:class:`rbp_llm.embed.SentenceEncoder`)."""

    model_id: str

    def encode(self, texts: Sequence[str], batch_size: int = 64) -> torch.Tensor: ...


@dataclass(frozen=True)
class Example:
    """One English sentence with its gold formula in rbplatform's logic syntax."""

    id: str
    nl: str
    ltl: str
    source: str


def normalise(text: str) -> str:
    """Case- and whitespace-insensitive form of a sentence: how a query recognises itself in a pool."""
    return " ".join(text.split()).casefold()


def cache_dir() -> Path:
    """The embedding cache: ``$RBP_CACHE_DIR/embeddings``, else ``~/.cache/rbplatform/embeddings``."""
    root = os.environ.get("RBP_CACHE_DIR")
    return Path(root) / "embeddings" if root else Path.home() / ".cache" / "rbplatform" / "embeddings"


def read_examples(source: str | Path) -> list[Example]:
    """The examples of one JSONL file, or of a shipped pool by name (``"babyai"``)."""
    from rbplatform.logic import parse

    if isinstance(source, str) and source in SHIPPED:
        name = f"rbp_llm/data/{SHIPPED[source]}"
        lines = _shipped(SHIPPED[source]).splitlines()
    else:
        path = Path(source)
        name = str(path)
        if not path.is_file():
            shipped = ", ".join(repr(s) for s in SHIPPED)
            raise RbpError(f"example pool {name} is not a file (nor a shipped pool: {shipped})")
        lines = path.read_text().splitlines()
    out = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        where = f"{name} line {n}"
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise RbpError(f"{where}: not JSON ({exc.msg})") from None
        if not isinstance(row, dict):
            row = {}
        formula = row.get("ltl_std", row.get("ltl"))
        if not isinstance(row.get("nl"), str) or not isinstance(formula, str):
            raise RbpError(f'{where}: a row needs "nl" and "ltl" (or "ltl_std") strings')
        try:
            parse(formula)
        except RbpError as exc:
            raise RbpError(f"{where}: the formula {formula!r} does not parse: {exc}") from None
        rid = row.get("id", f"{Path(name).stem}-{n}")
        out.append(Example(str(rid), row["nl"], formula, str(row.get("source", where))))
    return out


def _shipped(name: str) -> str:
    try:
        return resources.files("rbp_llm").joinpath("data", name).read_text()
    except (NotADirectoryError, TypeError):  # rbp_llm read as a namespace package (no __init__.py)
        return (Path(__file__).parent / "data" / name).read_text()


class ExamplePool:
    """Examples and their unit embeddings; :meth:`nearest` retrieves by cosine similarity."""

    def __init__(self, examples: Sequence[Example], encoder: Encoder | None = None):
        seen: dict[str, Example] = {}
        for e in examples:
            if e.id in seen:
                raise RbpError(f"example id {e.id!r} is used twice ({seen[e.id].source} and {e.source})")
            seen[e.id] = e
        self.examples = tuple(examples)
        self._encoder = encoder
        self._embeddings: torch.Tensor | None = None
        self._norm = [normalise(e.nl) for e in self.examples]

    @classmethod
    def load(cls, sources: Sequence[str | Path], encoder: Encoder | None = None) -> ExamplePool:
        """The examples of every source, in order (embeddings are computed on first use)."""
        if isinstance(sources, str | Path):
            sources = [sources]
        return cls([e for s in sources for e in read_examples(s)], encoder)

    def __len__(self) -> int:
        return len(self.examples)

    @property
    def encoder(self) -> Encoder:
        if self._encoder is None:
            from rbp_llm.embed import SentenceEncoder

            self._encoder = SentenceEncoder.load()
        return self._encoder

    def cache_key(self) -> str:
        """sha256 of the encoder's id and the pool's texts: the embeddings' file name."""
        h = hashlib.sha256(self.encoder.model_id.encode())
        for e in self.examples:
            h.update(b"\0" + e.nl.encode())
        return h.hexdigest()

    @property
    def embeddings(self) -> torch.Tensor:
        """(len(pool), dim) unit rows, from this process's memory, the disk cache, or the encoder."""
        if self._embeddings is None:
            key = self.cache_key()
            vecs = _MEMORY.get(key)
            if vecs is None:
                path = cache_dir() / f"{key}.pt"
                vecs = _read_cache(path, key, len(self))
                if vecs is None:
                    vecs = self.encoder.encode([e.nl for e in self.examples]).float()
                    _write_cache(path, key, vecs)
                _MEMORY[key] = vecs
            self._embeddings = vecs
        return self._embeddings

    def nearest(self, text: str, k: int, exclude: Callable[[Example], bool] | None = None) -> list[Example]:
        """The ``k`` examples most similar to ``text``, best first (ties by id), never ``text`` itself —
        or, given ``exclude``, none it marks (a lifted pool excludes by the original sentence)."""
        if k <= 0 or not self.examples:
            return []
        query = self.encoder.encode([text])[0].float()
        sims = (self.embeddings @ query).tolist()
        own = normalise(text)

        def excluded(i: int) -> bool:
            return exclude(self.examples[i]) if exclude else self._norm[i] == own

        ranked = sorted(
            (i for i in range(len(self)) if not excluded(i)),
            key=lambda i: (-round(sims[i], 6), self.examples[i].id),
        )
        return [self.examples[i] for i in ranked[:k]]


def _read_cache(path: Path, key: str, n: int) -> torch.Tensor | None:
    """The cached embeddings if the file holds this key's ``n`` unit rows; None (recompute) otherwise."""
    if not path.is_file():
        return None
    try:
        doc: Any = torch.load(path, map_location="cpu", weights_only=True)
        vecs = doc["embeddings"]
        ok = (
            doc.get("key") == key
            and isinstance(vecs, torch.Tensor)
            and vecs.dtype == torch.float32
            and vecs.ndim == 2
            and vecs.shape[0] == n
            and bool(torch.isfinite(vecs).all())
            and bool(torch.allclose(vecs.norm(dim=1), torch.ones(n), atol=1e-3))
        )
    except Exception:  # a truncated or foreign file: recompute
        return None
    return vecs if ok else None


def _write_cache(path: Path, key: str, vecs: torch.Tensor) -> None:
    """Write atomically; a cache that cannot be written only costs a recomputation next time."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        torch.save({"key": key, "embeddings": vecs.clone()}, tmp)
        os.replace(tmp, path)
    except OSError as exc:
        warnings.warn(f"could not cache example embeddings in {path}: {exc}", stacklevel=3)
