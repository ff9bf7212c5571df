"""The ``llm`` translator: LIMP's two stages against an OpenAI-compatible server, voted by DFA language.

A sentence whose referring expressions ground in the domain is *lifted* first (``rbplatform.referents``,
Lang2LTL): the model sees "go to A, then open B" and lifted examples, answers over the placeholders, and the
grounding puts the atoms back. Otherwise stage 1 asks for a formula over propositions the model names, with
the ``k`` examples most similar to the sentence, and stage 2 rewrites it with the domain's propositions
(skipped when stage 1 already used only those). Either way ``samples`` answers are asked for (the first
greedy, the others at ``temperature`` with seeds ``seed + i``), grammar-constrained where the server can
(``constraint``) and checked anyway: an answer that does not parse or ground is quoted back to the model, at
most ``repair_rounds`` times. The valid answers are grouped by language equivalence of their DFAs; each class
is a ``Reading`` scored by its share of the votes, so a split vote is an ambiguous translation.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from rbplatform.errors import RbpError
from rbplatform.logic import Formula, parse
from rbplatform.referents import Lifted, lift, lift_formula, lower, placeholder_vocabulary, unresolved_error
from rbplatform.translate import Reading, Translation, TranslationError, same_meaning
from rbplatform.vocabulary import Vocabulary

from . import prompts
from .client import ChatClient, LLMServerError, Message
from .grammar import NONE_ANSWER, formula_grammar

CONSTRAINTS = ("gbnf", "json_schema", "none")
FORMULA_SCHEMA = {
    "type": "object",
    "properties": {"formula": {"type": "string"}},
    "required": ["formula"],
    "additionalProperties": False,
}


class _Refused(Exception):
    """The model answered NONE: the propositions cannot state the instruction."""


@dataclass
class _Sample:
    seed: int
    temperature: float
    answers: list[str] = field(default_factory=list)  # every raw answer, repairs included, both stages
    stage1: str | None = None
    formula: Formula | None = None
    error: str | None = None
    refused: bool = False

    def record(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "temperature": self.temperature,
            "answers": self.answers,
            "stage1": self.stage1,
            "formula": None if self.formula is None else str(self.formula),
            "error": self.error,
            "refused": self.refused,
        }


def sha256(messages: Sequence[Message]) -> str:
    return hashlib.sha256(json.dumps(list(messages), sort_keys=True).encode()).hexdigest()


def vote(formulas: Sequence[Formula]) -> list[tuple[Formula, int]]:
    """``formulas`` grouped by language, each class with its size, largest first, earliest first on ties."""
    classes: list[list[Any]] = []
    for f in formulas:
        for c in classes:
            if same_meaning(c[0], f):
                c[1] += 1
                break
        else:
            classes.append([f, 1])
    return [(f, n) for f, n in sorted(classes, key=lambda c: -c[1])]


class LLMTranslator:
    """``rbplatform.translators: llm`` — options are the factory's keywords (``conf/translator/llm.yaml``)."""

    name = "llm"

    def __init__(
        self,
        base_url: str = "http://127.0.0.1:8080/v1",
        model: str = "local",
        api_key_env: str | None = None,
        examples: Sequence[str] = ("babyai",),
        k: int = 5,
        samples: int = 3,
        temperature: float = 0.7,
        seed: int = 0,
        stages: int = 2,
        constraint: str = "gbnf",
        repair_rounds: int = 2,
        max_tokens: int = 96,
        timeout: float = 60.0,
        retries: int = 3,
        embedding_model: str | None = None,
        lift: bool = True,
        min_agreement: float = 0.0,
    ):
        if constraint not in CONSTRAINTS:
            raise RbpError(f"llm constraint must be one of {', '.join(CONSTRAINTS)}, not {constraint!r}")
        if stages not in (1, 2):
            raise RbpError(f"llm stages must be 1 or 2, not {stages!r}")
        for option, value in (("samples", samples), ("k", k + 1), ("repair_rounds", repair_rounds + 1)):
            if not isinstance(value, int) or value < 1:
                raise RbpError(f"llm {option} must be a positive whole number (k and repair_rounds may be 0)")
        self.client = ChatClient(base_url, model, api_key_env, timeout, retries)
        self.sources = [examples] if isinstance(examples, str) else list(examples)
        self.k, self.samples, self.temperature, self.seed = k, samples, temperature, seed
        self.stages, self.constraint, self.repair_rounds = stages, constraint, repair_rounds
        self.max_tokens = max_tokens
        self.embedding_model = embedding_model
        self.lift = lift
        if not 0.0 <= min_agreement <= 1.0:
            raise RbpError(
                f"llm min_agreement must be a share of the samples in [0, 1], not {min_agreement!r}"
            )
        self.min_agreement = min_agreement
        self._pool = None
        self._lifted: dict[int, tuple[Vocabulary, Any, dict[str, str]]] = {}  # id(vocabulary) -> pool

    # -- the translator interface -------------------------------------------------------------------
    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        return self.revise(text, vocabulary, ())

    def revise(
        self, text: str, vocabulary: Vocabulary, history: Sequence[tuple[Translation, str]]
    ) -> Translation:
        """``text`` translated again after a person's corrections: ``history`` holds each earlier
        translation with what the person said about it; the model sees them as earlier turns."""
        if not re.search(r"[^\W\d_]", text):
            raise TranslationError("nothing to translate: the sentence has no words", text)
        started = time.monotonic()
        lifted = self._lifting(text, vocabulary)
        if lifted is not None:
            domain = placeholder_vocabulary(lifted, vocabulary)
            examples = self._lifted_examples(text, lifted, vocabulary)
            first = prompts.lifted(lifted.text, examples, domain)
            for translation, said in history:
                shown = lift_formula(translation.formula, lifted, vocabulary) or translation.formula
                first += prompts.correction(str(shown), said)
            runs = [self._sample_lifted(first, lifted, domain, vocabulary, i) for i in range(self.samples)]
        else:
            examples = self.pool().nearest(text, self.k) if self.k else []
            first = prompts.stage1(text, examples)
            for translation, said in history:
                first += prompts.correction(str(translation.formula), said)
            runs = [self._sample(text, vocabulary, first, i) for i in range(self.samples)]
        record = {
            "model": self.client.model,
            "base_url": self.client.base_url,
            "stages": "lifted" if lifted is not None else self.stages,
            "constraint": self.constraint,
            "examples": [e.id for e in examples],
            "prompt_sha256": sha256(first),
            "corrections": [said for _, said in history],
            "samples": [r.record() for r in runs],
            "seconds": round(time.monotonic() - started, 3),
        }
        valid = [r for r in runs if r.formula is not None]
        if not valid:
            raise self._failure(text, runs, vocabulary)
        classes = vote([r.formula for r in valid])
        record["votes"] = [n for _, n in classes]
        if classes[0][1] / self.samples < self.min_agreement:
            raise TranslationError(
                f"the model's samples disagree: the likeliest reading has {classes[0][1]} of {self.samples} "
                f"votes, below min_agreement {self.min_agreement:g} (readings: "
                + "; ".join(f"{f} ×{n}" for f, n in classes)
                + ")",
                text,
            )
        readings = tuple(
            Reading(f, n / self.samples, self._derivation(f, n, valid, examples, lifted)) for f, n in classes
        )
        extra = {"llm": record, **(lifted.as_dict() if lifted is not None else {})}
        return Translation(text, readings, self.name, extra)

    # -- one sample -----------------------------------------------------------------------------------
    def _sample(self, text: str, vocabulary: Vocabulary, first: list[Message], i: int) -> _Sample:
        sample = _Sample(self.seed + i, 0.0 if i == 0 else self.temperature)
        try:
            if self.stages == 1:
                sample.formula = self._ask(sample, first, vocabulary)
                return sample
            formula = self._ask(sample, first, None)
            sample.stage1 = str(formula)
            if not all(a in vocabulary for a in formula.atoms):  # stage 2 grounds what is not the domain's
                formula = self._ask(sample, prompts.stage2(text, sample.stage1, vocabulary), vocabulary)
            sample.formula = formula
        except _Refused:
            sample.refused = True
        except LLMServerError:
            raise  # the server, not the answer: no other sample would fare better
        except RbpError as exc:
            sample.error = str(exc)
        return sample

    def _sample_lifted(
        self, first: list[Message], lifted: Lifted, domain: Vocabulary, vocabulary: Vocabulary, i: int
    ) -> _Sample:
        """One answer over the placeholders, its atoms put back (the grounding is the lifting's)."""
        sample = _Sample(self.seed + i, 0.0 if i == 0 else self.temperature)
        try:
            formula = self._ask(sample, first, domain)
            sample.stage1 = str(formula)
            sample.formula = lower(formula, lifted, vocabulary)
            vocabulary.check(sorted(sample.formula.atoms))
        except _Refused:
            sample.refused = True
        except LLMServerError:
            raise
        except RbpError as exc:
            sample.formula, sample.error = None, str(exc)
        return sample

    def _lifting(self, text: str, vocabulary: Vocabulary) -> Lifted | None:
        """``text`` lifted, or None: lifting is off, finds no referent, or no pool example lifts over this
        domain (then the unlifted examples at least show the formula syntax)."""
        if not self.lift:
            return None
        lifted = lift(text, vocabulary)
        if lifted.unresolved:  # a referent the domain cannot ground: an error that names it, never a guess
            raise unresolved_error(text, lifted.unresolved[0], vocabulary)
        if not lifted.referents or (self.k and not len(self._lifted_pool(vocabulary)[0])):
            return None
        return lifted

    def _lifted_examples(self, text: str, lifted: Lifted, vocabulary: Vocabulary) -> list:
        """The ``k`` lifted examples nearest the lifted sentence, never one lifted from ``text`` itself."""
        if not self.k:
            return []
        from .examples import normalise

        pool, originals = self._lifted_pool(vocabulary)
        own = normalise(text)
        return pool.nearest(lifted.text, self.k, lambda e: originals[e.id] == own)

    def _lifted_pool(self, vocabulary: Vocabulary) -> tuple[Any, dict[str, str]]:
        """The example pool lifted over ``vocabulary`` (the examples whose atoms all lift, each lifted
        sentence once) and each example's original sentence, normalised."""
        key = id(vocabulary)
        if key not in self._lifted:
            from .examples import Example, ExamplePool, normalise

            kept: dict[tuple[str, str], Example] = {}
            originals: dict[str, str] = {}
            for e in self.pool().examples:
                lifted = lift(e.nl, vocabulary)
                formula = lift_formula(parse(e.ltl), lifted, vocabulary) if lifted.referents else None
                if formula is not None and (lifted.text.lower(), str(formula)) not in kept:
                    kept[lifted.text.lower(), str(formula)] = Example(
                        e.id, lifted.text, str(formula), e.source
                    )
                    originals[e.id] = normalise(e.nl)
            pool = ExamplePool(list(kept.values()), encoder=self.pool().encoder)
            self._lifted[key] = (vocabulary, pool, originals)
        _, pool, originals = self._lifted[key]
        return pool, originals

    def _ask(
        self,
        sample: _Sample,
        messages: list[Message],
        vocabulary: Vocabulary | None,
    ) -> Formula:
        """Ask until an answer parses (and grounds in ``vocabulary``, if given); quote each complaint back to
        the model, at most ``repair_rounds`` times."""
        grammar = formula_grammar(vocabulary) if self.constraint == "gbnf" else None
        schema = FORMULA_SCHEMA if self.constraint == "json_schema" else None
        messages = list(messages)
        for round_ in range(self.repair_rounds + 1):
            completion = self.client.chat(
                messages,
                temperature=sample.temperature,
                seed=sample.seed + 1000 * round_,
                max_tokens=self.max_tokens,
                grammar=grammar,
                json_schema=schema,
            )
            sample.answers.append(completion.text)
            answer = self._extract(completion.text)
            if answer == NONE_ANSWER:
                raise _Refused
            try:
                if completion.finish_reason == "length":
                    raise RbpError(f"the answer was cut off after {self.max_tokens} tokens")
                formula = parse(answer)
                if vocabulary is not None:
                    vocabulary.check(sorted(formula.atoms))
                return formula
            except RbpError as exc:
                if round_ == self.repair_rounds:
                    raise
                messages += prompts.repair(answer, str(exc))
        raise AssertionError("unreachable")

    def _extract(self, raw: str) -> str:
        """The formula in an answer: the JSON object's field, else the first line without decoration."""
        text = raw.strip()
        if self.constraint == "json_schema":
            try:
                value = json.loads(text)
                text = value["formula"] if isinstance(value, dict) else text
            except (ValueError, KeyError):
                pass
        text = re.sub(r"^```\w*|```$", "", str(text).strip()).strip()
        line = next((ln for ln in text.splitlines() if ln.strip()), "")
        return (
            re.sub(r"^(formula|ltl|answer)\s*:\s*", "", line.strip(), flags=re.IGNORECASE).strip("`").strip()
        )

    # -- results ---------------------------------------------------------------------------------------
    def _derivation(
        self, formula: Formula, votes: int, valid: list[_Sample], examples, lifted: Lifted | None
    ) -> tuple[str, ...]:
        first = next(r for r in valid if same_meaning(r.formula, formula))
        lines = [f"votes: {votes} of {self.samples} samples ({self.client.model})"]
        if examples:
            lines.append(
                "examples: " + ", ".join(e.id for e in examples[:3]) + (" …" if len(examples) > 3 else "")
            )
        if lifted is not None:
            lines += [f"lifted: {lifted.text} → {first.stage1}", f"grounded: {first.formula}"]
            return tuple(lines)
        if first.stage1 is not None:
            lines.append(f"stage 1: {first.stage1}")
        lines.append(f"{'stage 2' if self.stages == 2 else 'answer'}: {first.formula}")
        return tuple(lines)

    def _failure(self, text: str, runs: list[_Sample], vocabulary: Vocabulary) -> TranslationError:
        refused = sum(r.refused for r in runs)
        if refused * 2 >= len(runs):
            return TranslationError(
                f"the model ({self.client.model}) says the propositions of {vocabulary.name} cannot state "
                f"this ({refused} of {len(runs)} samples answered {NONE_ANSWER})",
                text,
            )
        error = next(r.error for r in runs if r.error)
        return TranslationError(
            f"the model ({self.client.model}) gave no valid formula in {len(runs)} samples of "
            f"{self.repair_rounds + 1} tries each; the last complaint: {error.splitlines()[0]}",
            text,
        )

    def pool(self):
        """The example pool (loaded, with the sentence encoder, on first use)."""
        if self._pool is None:
            from .embed import SentenceEncoder
            from .examples import ExamplePool

            self._pool = ExamplePool.load(self.sources, encoder=SentenceEncoder.load(self.embedding_model))
        return self._pool
