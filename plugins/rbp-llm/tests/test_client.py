"""The OpenAI-compatible client against HTTP servers that misbehave on purpose (a real socket each), and
against the real llama.cpp server: retries, clear errors, and an API key that never leaks."""

from __future__ import annotations

import json

import pytest

from rbp_llm.client import ChatClient, LLMServerError
from rbp_llm.serve import free_port

from .conftest import COMPLETION

KEY = "sk-test-0123456789abcdef"


def test_a_completion_sends_the_model_grammar_seed_and_key(scripted, monkeypatch):
    monkeypatch.setenv("RBP_TEST_KEY", KEY)
    url, seen = scripted([(200, json.dumps(COMPLETION))])
    answer = ChatClient(url, "m", "RBP_TEST_KEY").chat(
        [{"role": "user", "content": "hi"}], seed=7, grammar="g"
    )
    assert (answer.text, answer.finish_reason) == ("F a", "stop")
    (request,) = seen
    assert request["path"] == "/v1/chat/completions"
    assert request["headers"]["Authorization"] == f"Bearer {KEY}"
    assert {k: request["body"][k] for k in ("model", "seed", "grammar")} == {
        "model": "m",
        "seed": 7,
        "grammar": "g",
    }


def test_server_errors_are_retried_with_backoff_then_succeed(scripted):
    url, seen = scripted([(503, "{}"), (500, "{}"), (200, json.dumps(COMPLETION))])
    assert ChatClient(url, "m", retries=3, backoff=0.01).chat([]).text == "F a"
    assert len(seen) == 3


def test_a_refusal_quotes_the_servers_message_not_the_key(scripted, monkeypatch):
    monkeypatch.setenv("RBP_TEST_KEY", KEY)
    url, seen = scripted([(401, json.dumps({"error": {"message": f"bad key {KEY}"}}))])
    with pytest.raises(LLMServerError) as caught:
        ChatClient(url, "m", "RBP_TEST_KEY", backoff=0.01).chat([])
    assert "HTTP 401: bad key ***" in str(caught.value) and KEY not in str(caught.value)
    assert len(seen) == 1  # a 4xx is not retried


@pytest.mark.parametrize("body", ["<html>oops</html>", json.dumps({"choices": []}), json.dumps({"x": 1})])
def test_garbage_is_one_clear_error(scripted, body):
    url, _ = scripted([(200, body)])
    with pytest.raises(LLMServerError, match="not an OpenAI chat completion"):
        ChatClient(url, "m").chat([])


def test_a_server_that_is_down_is_named_after_the_retries():
    url = f"http://127.0.0.1:{free_port()}/v1"
    with pytest.raises(
        LLMServerError, match=r"cannot reach the model server at .* after 3 tries; is it running"
    ):
        ChatClient(url, "m", retries=2, backoff=0.01).chat([])


def test_a_missing_key_variable_is_named(monkeypatch):
    monkeypatch.delenv("RBP_TEST_KEY", raising=False)
    with pytest.raises(LLMServerError, match=r"RBP_TEST_KEY .* is not set"):
        ChatClient("http://127.0.0.1:1/v1", "m", "RBP_TEST_KEY").chat([])


def test_the_real_server_follows_the_grammar_and_repeats_a_seed(llama_server):
    client = ChatClient(llama_server.base_url, "tiny")
    messages = [{"role": "user", "content": "Instruction: go to the red ball"}]
    grammar = 'root ::= "F " ("at_red_ball" | "at_blue_box")'
    answers = [client.chat(messages, temperature=1.0, seed=s, grammar=grammar).text for s in (1, 2, 3, 1)]
    assert all(a in ("F at_red_ball", "F at_blue_box") for a in answers), answers
    assert answers[0] == answers[3]
