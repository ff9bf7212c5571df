"""A local llama.cpp server (``llama-cpp-python[server]``) as a context manager, for tests and evaluations.

    python -m rbp_llm.serve --model M.gguf [--port 8080]     # until Ctrl-C; base_url http://127.0.0.1:8080/v1

The translator itself needs no part of this: it talks to any OpenAI-compatible ``base_url``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import requests

from rbplatform.errors import RbpError

INSTALL = 'pip install "llama-cpp-python[server]==0.3.38" (an sdist: the first build compiles llama.cpp)'


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LlamaServer:
    """``python -m llama_cpp.server`` on 127.0.0.1 for ``model`` (a GGUF file), started and stopped here."""

    def __init__(self, model: str | Path, port: int = 0, n_ctx: int = 2048, threads: int = 1):
        self.model = Path(model)
        self.port = port or free_port()
        self.n_ctx, self.threads = n_ctx, threads
        self.process: subprocess.Popen | None = None
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 (the server's output, read on failure)

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def start(self, timeout: float = 120.0) -> LlamaServer:
        if importlib.util.find_spec("llama_cpp") is None:
            raise RbpError(f"llama.cpp's Python server is not installed: {INSTALL}")
        if not self.model.is_file():
            raise RbpError(f"no GGUF model at {self.model}")
        command = [
            sys.executable, "-m", "llama_cpp.server", "--model", str(self.model), "--host", "127.0.0.1",
            "--port", str(self.port), "--n_ctx", str(self.n_ctx), "--n_threads", str(self.threads),
            "--n_threads_batch", str(self.threads),
        ]  # fmt: skip
        self.process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RbpError(
                    f"the llama.cpp server exited with status {self.process.returncode}:\n{self.log()}"
                )
            try:
                if requests.get(self.base_url + "/models", timeout=2).ok:
                    return self
            except requests.exceptions.RequestException:
                pass
            time.sleep(0.2)
        log = self.log()
        self.stop()
        raise RbpError(f"the llama.cpp server did not come up within {timeout:g} s:\n{log}")

    def log(self, tail: int = 2000) -> str:
        self._log.seek(0)
        return self._log.read().decode(errors="replace")[-tail:]

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process = None

    def __enter__(self) -> LlamaServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rbp_llm.serve", description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="a GGUF model file")
    parser.add_argument("--port", type=int, default=8080)
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args(argv)
    try:
        with LlamaServer(args.model, args.port, threads=args.threads) as server:
            print(f"serving {args.model} at {server.base_url} (Ctrl-C stops)", flush=True)
            server.process.wait()
    except RbpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
