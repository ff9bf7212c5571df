"""``python -m rbplatform.server {run,start,stop,status}``: the tracking server from the command line."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Sequence
from typing import Any

from rbplatform.server import ServerError, TrackingServer
from rbplatform.server.mlflow_server import dashboard_url


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m rbplatform.server",
        description="An MLflow tracking server on PostgreSQL, on 127.0.0.1 (runs: logger.tracking_uri=URL).",
    )
    parser.add_argument(
        "command",
        choices=["run", "start", "stop", "status"],
        help="run: in the foreground until Ctrl-C; start: in the background; stop; status",
    )
    parser.add_argument("--dir", default=".rbp-server", help="the server's folder (default: .rbp-server)")
    parser.add_argument("--port", type=int, default=5000, help="the MLflow server's port (0: a free one)")
    parser.add_argument("--workers", type=int, default=2, help="MLflow server worker processes (default: 2)")
    return parser


def _stop_on_signal(_signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if not 0 <= args.port < 65536 or args.workers < 1:
        print("rbplatform.server: error: --port must be 0-65535 and --workers at least 1", file=sys.stderr)
        return 2
    server = TrackingServer(args.dir, port=args.port, workers=args.workers)
    try:
        if args.command == "status":
            print(json.dumps(server.status(), indent=2))
        elif args.command == "stop":
            server.stop()
            print(f"rbplatform.server: stopped the tracking server of {server.folder}")
        else:
            url = server.start()
            print(f"rbplatform.server: MLflow on PostgreSQL at {url} (folder {server.folder})")
            print(f"rbplatform.server: send runs there with  rbp-train logger.tracking_uri={url}")
            print(f"rbplatform.server: the dashboard (model-training view): {dashboard_url(url)}")
            if args.command == "run":
                _serve(server)
    except ServerError as exc:
        print(f"rbplatform.server: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _serve(server: TrackingServer) -> None:
    """Wait until Ctrl-C (or SIGTERM, or the MLflow server's exit), then stop both servers."""
    signal.signal(signal.SIGTERM, _stop_on_signal)
    print("rbplatform.server: Ctrl-C stops it")
    try:
        code = server.mlflow.process.wait()
        print(f"rbplatform.server: the MLflow server exited ({code}):", file=sys.stderr)
        print(server.mlflow.tail(), file=sys.stderr)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
        print("rbplatform.server: stopped")


if __name__ == "__main__":
    sys.exit(main())
