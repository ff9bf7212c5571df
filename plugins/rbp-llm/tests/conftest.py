"""A real llama.cpp server per test process, serving the tiny random-weight model ``tiny_model.py`` writes.

Skipped, with the reason, where ``llama-cpp-python[server]`` is missing (`make test` installs it).
"""

from __future__ import annotations

import importlib.util
import json
import threading
from collections.abc import Callable, Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest
import torch

from rbp_llm.embed import INSTALL_HINT, MODEL_PACKAGE, SentenceEncoder
from rbp_llm.serve import INSTALL, LlamaServer

from .tiny_model import write

Reply = tuple[int, str]


def completion(text: str, finish_reason: str = "stop") -> str:
    return json.dumps(
        {"choices": [{"message": {"role": "assistant", "content": text}, "finish_reason": finish_reason}]}
    )


COMPLETION = json.loads(completion("F a"))


@pytest.fixture(scope="module")
def encoder() -> SentenceEncoder:
    """The packaged all-MiniLM-L6-v2, loaded once per test module (skipped where it is not installed)."""
    if importlib.util.find_spec(MODEL_PACKAGE) is None:
        pytest.skip(f"the embedding model is not installed ({INSTALL_HINT})")
    torch.set_num_threads(1)
    return SentenceEncoder.load()


@pytest.fixture(scope="session")
def tiny_model(tmp_path_factory) -> str:
    return str(write(tmp_path_factory.mktemp("model") / "tiny.gguf"))


@pytest.fixture(scope="session")
def llama_server(tiny_model) -> Iterator[LlamaServer]:
    if importlib.util.find_spec("llama_cpp") is None:
        pytest.skip(f"llama.cpp's server is not installed: {INSTALL}")
    with LlamaServer(tiny_model) as server:
        yield server


@pytest.fixture
def scripted() -> Iterator[Callable[[list[Reply]], tuple[str, list[dict]]]]:
    """A server that answers its requests with the given (status, body) replies in turn; it records the
    requests (headers and JSON bodies)."""
    servers = []

    def start(replies: list[Reply]) -> tuple[str, list[dict]]:
        seen: list[dict] = []

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                body = self.rfile.read(int(self.headers["Content-Length"]))
                seen.append({"headers": dict(self.headers), "body": json.loads(body), "path": self.path})
                status, text = replies[min(len(seen), len(replies)) - 1]
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.end_headers()
                self.wfile.write(text.encode())

            def log_message(self, *args: object) -> None:
                pass

        server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/v1", seen

    yield start
    for server in servers:
        server.shutdown()
        server.server_close()
