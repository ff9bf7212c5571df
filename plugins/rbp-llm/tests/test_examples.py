"""Example pools: loading, retrieval order, self-exclusion, the embedding cache, the shipped BabyAI pool."""

import json
import re

import pytest
import torch

from rbp_llm import examples as ex
from rbp_llm.examples import Example, ExamplePool
from rbplatform import plugins
from rbplatform.errors import RbpError
from rbplatform.logic import parse

WORDS = ("red", "blue", "ball", "key", "door", "box", "open", "go")


class BagOfWords:
    """A fake encoder: unit counts of a few words (so "a" and "the" tie); it counts its calls."""

    model_id = "bag-of-words"

    def __init__(self):
        self.calls = 0

    def encode(self, texts, batch_size=64):
        self.calls += 1
        vecs = torch.tensor([[t.lower().split().count(w) for w in WORDS] + [0.5] for t in texts])
        return torch.nn.functional.normalize(vecs.float(), dim=-1)


def write(path, rows):
    path.write_text("".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in rows))
    return path


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    """Each test its own disk cache and an empty in-process one."""
    monkeypatch.setenv("RBP_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(ex, "_MEMORY", {})
    return tmp_path / "cache" / "embeddings"


@pytest.fixture
def small(tmp_path):
    return write(
        tmp_path / "small.jsonl",
        [
            {"id": "z", "nl": "go to the red ball", "ltl": "F at_red_ball"},
            {"id": "a", "nl": "go to a red ball", "ltl": "F at_red_ball"},
            {"id": "m", "nl": "open the blue door", "ltl": "F opened_blue_door", "source": "by hand"},
            {"nl": "go to the blue key", "ltl": "F[prefix] ignored", "ltl_std": "F at_blue_key"},
            "",
            {"id": "b", "nl": "open the box", "ltl": "F opened_box"},
        ],
    )


def test_load_reads_rows_ids_and_ltl_std(small):
    pool = ExamplePool.load([small], encoder=BagOfWords())
    assert len(pool) == 5
    assert pool.examples[2] == Example("m", "open the blue door", "F opened_blue_door", "by hand")
    fourth = pool.examples[3]
    assert (fourth.id, fourth.ltl, fourth.source) == ("small-4", "F at_blue_key", f"{small} line 4")


@pytest.mark.parametrize(
    ("row", "message"),
    [
        (
            {"nl": "go to the red ball", "ltl": "F (at_red_ball"},
            r"line 2: the formula 'F \(at_red_ball' does not",
        ),
        ({"nl": "go to the red ball"}, r'line 2: a row needs "nl" and "ltl"'),
        ({"nl": 3, "ltl": "F a"}, r'line 2: a row needs "nl"'),
        ("[1, 2]", r'line 2: a row needs "nl"'),
        ("{nl: 1}", r"line 2: not JSON"),
    ],
)
def test_bad_rows_name_the_file_and_line(tmp_path, row, message):
    path = write(tmp_path / "bad.jsonl", [{"nl": "open a door", "ltl": "F opened_door"}, row])
    with pytest.raises(RbpError, match=re.escape(str(path)) + " " + message):
        ExamplePool.load([path], encoder=BagOfWords())


def test_missing_file_and_duplicate_ids(tmp_path, small):
    with pytest.raises(RbpError, match=r"is not a file .*'babyai'"):
        ExamplePool.load([tmp_path / "nowhere.jsonl"])
    with pytest.raises(RbpError, match="example id 'z' is used twice"):
        ExamplePool.load([small, small])


def test_nearest_best_first_ties_by_id_and_never_itself(small):
    pool = ExamplePool.load(str(small), encoder=BagOfWords())
    # "go to the red ball" and "go to a red ball" embed alike: the tie goes to the smaller id
    assert [e.id for e in pool.nearest("go to red ball", 3)] == ["a", "z", "small-4"]
    # the query's own row is never returned, whatever its case and spacing
    assert [e.id for e in pool.nearest("  Go to a   RED ball ", 2)] == ["z", "small-4"]
    assert [e.id for e in pool.nearest("open the box", 1)] == ["m"]
    assert len(pool.nearest("go", 50)) == 5 and pool.nearest("go", 0) == []


def test_embeddings_are_cached_on_disk_and_reused(small, cache):
    first = BagOfWords()
    vecs = ExamplePool.load([small], encoder=first).embeddings
    assert first.calls == 1 and len(list(cache.glob("*.pt"))) == 1
    ex._MEMORY.clear()  # a new process
    second = BagOfWords()
    pool = ExamplePool.load([small], encoder=second)
    assert torch.equal(pool.embeddings, vecs) and second.calls == 0
    pool.nearest("open a door", 2)
    assert second.calls == 1  # the query only


def test_same_pool_is_embedded_once_per_process(small, cache):
    enc = BagOfWords()
    assert ExamplePool.load([small], encoder=enc).embeddings.shape == (5, 9)
    for path in cache.glob("*.pt"):
        path.unlink()
    assert ExamplePool.load([small], encoder=enc).embeddings.shape == (5, 9)
    assert enc.calls == 1


def test_a_garbage_or_stale_cache_is_recomputed(small, tmp_path, cache):
    enc = BagOfWords()
    pool = ExamplePool.load([small], encoder=enc)
    good = pool.embeddings.clone()
    path = cache / f"{pool.cache_key()}.pt"
    for bad in (b"not a torch file", None):
        if bad is None:  # the embeddings of another pool of the same size, under this pool's name
            rows = [{"nl": f"go to box {i}", "ltl": "F a"} for i in range(len(pool))]
            other = ExamplePool.load([write(tmp_path / "o.jsonl", rows)], encoder=enc)
            assert other.embeddings.shape == (5, 9)
            path.write_bytes((cache / f"{other.cache_key()}.pt").read_bytes())
        else:
            path.write_bytes(bad)
        ex._MEMORY.clear()
        enc.calls = 0
        again = ExamplePool.load([small], encoder=enc)
        assert torch.equal(again.embeddings, good) and enc.calls == 1
        assert torch.load(path, weights_only=True)["key"] == pool.cache_key()  # rewritten


def test_the_key_depends_on_texts_and_model(small, tmp_path):
    a = ExamplePool.load([small], encoder=BagOfWords())
    other = BagOfWords()
    other.model_id = "another model"
    assert a.cache_key() != ExamplePool.load([small], encoder=other).cache_key()
    edited = write(tmp_path / "e.jsonl", [{"nl": "go to the red ball!", "ltl": "F at_red_ball"}])
    assert a.cache_key() != ExamplePool.load([edited], encoder=BagOfWords()).cache_key()


def test_shipped_pool_parses_over_babyai_atoms():
    from rbp_babyai.dataset import babyai_levels

    pool = ExamplePool.load(["babyai"], encoder=BagOfWords())
    vocab = plugins.load("fluents", "babyai").vocabulary()
    assert 200 <= len(pool) <= 600
    for e in pool.examples:
        vocab.check(parse(e.ltl).atoms)
        assert re.fullmatch(r"babyai-[A-Za-z0-9]+-v\d-1\d{4}|bolt-\d+", e.id), e.id
    assert len({ex.normalise(e.nl) for e in pool.examples}) == len(pool)
    named = set(re.findall(r"BabyAI-[\w-]+", " ".join(e.source for e in pool.examples)))
    assert named == set(babyai_levels())
    bolts = {e.nl: e.ltl for e in pool.examples if e.id.startswith("bolt-")}
    assert bolts["go to a box and immediately open it"] == "F(at_box & X opened_box)"


def test_shipped_pool_retrieves_paraphrases(encoder):
    pool = ExamplePool.load(["babyai"], encoder=encoder)
    near = pool.nearest("grab a key and hold it until you get to a box, then let go of it", 3)
    assert "bolt-2" in [e.id for e in near]
    near = pool.nearest("go to the red box", 5)
    assert "go to the red box" not in [e.nl for e in near] and "at_red_box" in near[0].ltl
    assert pool.embeddings.shape == (len(pool), 384)
