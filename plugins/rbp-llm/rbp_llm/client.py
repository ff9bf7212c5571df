"""A client of any OpenAI-compatible chat-completions endpoint (llama.cpp's server, vLLM, Ollama, OpenAI).

The API key is read, at each request, from the environment variable the configuration names; it is never
stored on the client, logged, put in a record or quoted in an error. Connection failures, timeouts, 429 and
5xx answers are retried with exponential backoff; any other failure is one :class:`LLMServerError` that says
which server, what it answered and what to check.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import requests

from rbplatform.errors import RbpError

Message = Mapping[str, str]  # {"role": "system" | "user" | "assistant", "content": ...}
RETRIED_STATUS = frozenset({408, 429, 500, 502, 503, 504})


class LLMServerError(RbpError):
    """The model server could not be reached, refused the request, or answered something unusable."""


@dataclass(frozen=True)
class Completion:
    """One answer: its text, why the server stopped, and what the server said it ran."""

    text: str
    finish_reason: str | None
    model: str | None
    usage: Mapping[str, int] = field(default_factory=dict)


@dataclass
class ChatClient:
    """``POST {base_url}/chat/completions`` with retries; ``base_url`` ends in ``/v1`` for most servers."""

    base_url: str
    model: str
    api_key_env: str | None = None
    timeout: float = 60.0
    retries: int = 3
    backoff: float = 0.5
    _session: requests.Session = field(default_factory=requests.Session, init=False, repr=False)

    def __post_init__(self) -> None:
        self.base_url = self.base_url.rstrip("/")
        if not self.base_url.startswith(("http://", "https://")):
            raise LLMServerError(f"llm base_url must start with http:// or https://, not {self.base_url!r}")

    def _headers(self) -> dict[str, str]:
        headers = {"Content-Type": "application/json"}
        if self.api_key_env:
            key = os.environ.get(self.api_key_env)
            if not key:
                raise LLMServerError(
                    f"the environment variable {self.api_key_env} (llm api_key_env) is not set; "
                    "export the API key there, or set api_key_env to null for a server without keys"
                )
            headers["Authorization"] = f"Bearer {key}"
        return headers

    def _scrub(self, text: str) -> str:
        """``text`` with the API key (should a server echo it) replaced."""
        key = os.environ.get(self.api_key_env) if self.api_key_env else None
        return text.replace(key, "***") if key else text

    def chat(
        self,
        messages: Sequence[Message],
        *,
        temperature: float = 0.0,
        seed: int | None = None,
        max_tokens: int = 128,
        grammar: str | None = None,
        json_schema: Mapping[str, Any] | None = None,
        stop: Sequence[str] = (),
    ) -> Completion:
        """One chat completion. ``grammar`` (GBNF) is llama.cpp's constrained decoding; ``json_schema``
        the ``response_format`` that llama.cpp, vLLM and OpenAI accept."""
        body: dict[str, Any] = {
            "model": self.model,
            "messages": [dict(m) for m in messages],
            "temperature": temperature,
            "max_tokens": max_tokens,
        }
        if seed is not None:
            body["seed"] = seed
        if grammar is not None:
            body["grammar"] = grammar
        if json_schema is not None:
            body["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": "answer", "schema": dict(json_schema), "strict": True},
            }
        if stop:
            body["stop"] = list(stop)
        return self._parse(self._post("/chat/completions", body))

    def _post(self, path: str, body: Mapping[str, Any]) -> Any:
        url = self.base_url + path
        headers = self._headers()
        for attempt in range(self.retries + 1):
            last = attempt == self.retries
            try:
                response = self._session.post(url, json=body, headers=headers, timeout=self.timeout)
            except requests.exceptions.Timeout:
                if last:
                    raise LLMServerError(
                        f"the model server at {self.base_url} did not answer within {self.timeout:g} s "
                        f"({self.retries + 1} tries); raise llm timeout or check the server"
                    ) from None
            except requests.exceptions.RequestException as exc:
                if last:
                    raise LLMServerError(
                        f"cannot reach the model server at {self.base_url} ({type(exc).__name__}) after "
                        f"{self.retries + 1} tries; is it running? (docs/translators-llm.md: server recipes)"
                    ) from None
            else:
                if response.status_code < 400:
                    try:
                        return response.json()
                    except ValueError:
                        raise self._garbage(response.text) from None
                if response.status_code not in RETRIED_STATUS or last:
                    raise LLMServerError(
                        f"the model server at {self.base_url} refused the request: HTTP "
                        f"{response.status_code}: {self._scrub(_error_text(response))}"
                    )
            time.sleep(self.backoff * 2**attempt)
        raise AssertionError("unreachable")

    def _garbage(self, text: str) -> LLMServerError:
        shown = self._scrub(text.strip())[:200] or "(an empty body)"
        return LLMServerError(
            f"the model server at {self.base_url} answered something that is not an OpenAI chat "
            f"completion: {shown!r}"
        )

    def _parse(self, data: Any) -> Completion:
        try:
            choice = data["choices"][0]
            text = choice["message"]["content"]
            if not isinstance(text, str):
                raise TypeError
        except (KeyError, IndexError, TypeError):
            raise self._garbage(json.dumps(data) if not isinstance(data, str) else data) from None
        usage = data.get("usage") if isinstance(data.get("usage"), dict) else {}
        return Completion(text, choice.get("finish_reason"), data.get("model"), usage)


def _error_text(response: requests.Response) -> str:
    """The server's own error message, if its body has one, else the body's start."""
    try:
        data = response.json()
    except ValueError:
        return response.text.strip()[:300] or response.reason
    if isinstance(data, dict):
        error = data.get("error", data.get("detail", data))
        if isinstance(error, dict):
            error = error.get("message", error)
        return str(error)[:300]
    return str(data)[:300]
