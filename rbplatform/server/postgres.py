"""A PostgreSQL cluster of the project's own, in a folder: initialised once, started on a loopback port.

PostgreSQL refuses to run as root; started by root, every PostgreSQL program runs as the ``postgres``
account (which Debian's package creates), and the cluster's folder is that account's.
"""

from __future__ import annotations

import os
import pwd
import re
import secrets
import shutil
import stat
import subprocess
from collections.abc import Iterator
from pathlib import Path

from rbplatform.errors import RbpError

SERVICE_ACCOUNT = "postgres"
SUPERUSER = "rbp"
_INSTALL_HINT = "install Debian's postgresql package (`make system` does)"


class ServerError(RbpError):
    """PostgreSQL or the MLflow server cannot be found, started or reached."""


def _bindir_candidates() -> Iterator[Path]:
    if os.environ.get("RBP_PG_BINDIR"):
        yield Path(os.environ["RBP_PG_BINDIR"])
    on_path = shutil.which("initdb")
    if on_path:
        yield Path(on_path).resolve().parent
    pg_config = shutil.which("pg_config")
    if pg_config:
        out = subprocess.run([pg_config, "--bindir"], capture_output=True, text=True, check=False)
        if out.returncode == 0 and out.stdout.strip():
            yield Path(out.stdout.strip())

    def version(path: Path) -> tuple[int, ...]:
        return tuple(int(n) for n in re.findall(r"\d+", path.parent.name)) or (0,)

    # Debian's layout: one folder per major version, the server programs off PATH
    yield from sorted(Path("/usr/lib/postgresql").glob("*/bin"), key=version, reverse=True)


def find_bindir() -> Path:
    """The folder of PostgreSQL's server programs (``initdb``, ``pg_ctl``, ``postgres``).

    Looked for in ``$RBP_PG_BINDIR``, beside an ``initdb`` on PATH, at ``pg_config --bindir``, then in
    Debian's ``/usr/lib/postgresql/<version>/bin`` (newest first).
    """
    for folder in _bindir_candidates():
        if all((folder / name).is_file() for name in ("initdb", "pg_ctl", "postgres")):
            return folder
    raise ServerError(f"PostgreSQL's server programs (initdb, pg_ctl) are not installed: {_INSTALL_HINT}")


def _service_user() -> pwd.struct_passwd | None:
    """The account PostgreSQL runs as: None (the caller) unless the caller is root."""
    if os.geteuid() != 0:
        return None
    try:
        return pwd.getpwnam(SERVICE_ACCOUNT)
    except KeyError:
        raise ServerError(
            f"PostgreSQL does not run as root and there is no {SERVICE_ACCOUNT!r} account: {_INSTALL_HINT}"
        ) from None


def _check_reachable(folder: Path, account: pwd.struct_passwd) -> None:
    """Every folder above ``folder`` must let ``account`` pass (PostgreSQL opens its files by path)."""
    for parent in folder.resolve().parents:
        info = parent.stat()
        if info.st_uid != account.pw_uid and not info.st_mode & stat.S_IXOTH:
            raise ServerError(
                f"PostgreSQL runs as {account.pw_name!r}, which cannot enter {parent} "
                f"(mode {stat.filemode(info.st_mode)}): choose a server folder it can reach"
            )


class Postgres:
    """The cluster in ``folder`` (``data/``, its log ``postgres.log``), listening on 127.0.0.1 only."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder).absolute()
        self.data = self.folder / "data"
        self.log = self.folder / "postgres.log"
        self.bindir = find_bindir()
        self.account = _service_user()
        self.port: int | None = None

    @property
    def password(self) -> str:
        return (self.folder / "password").read_text().strip()

    def _run(self, program: str, *args: str) -> subprocess.CompletedProcess[str]:
        as_user = {}
        if self.account is not None:
            as_user = {"user": self.account.pw_uid, "group": self.account.pw_gid, "extra_groups": []}
        done = subprocess.run(
            [str(self.bindir / program), *args],
            capture_output=True,
            text=True,
            cwd=self.folder,
            check=False,
            **as_user,
        )
        if done.returncode != 0:
            detail = (done.stderr or done.stdout).strip().splitlines()[-3:]
            raise ServerError(f"PostgreSQL's {program} failed: {' / '.join(detail)} (log: {self.log})")
        return done

    def _own(self, path: Path) -> None:
        if self.account is not None:
            os.chown(path, self.account.pw_uid, self.account.pw_gid)

    def init(self) -> bool:
        """Create the cluster (a superuser with a generated password) unless it exists; True if created."""
        if (self.data / "PG_VERSION").is_file():
            return False
        self.folder.mkdir(parents=True, exist_ok=True)
        if self.account is not None:
            _check_reachable(self.folder, self.account)
        secret = self.folder / "password"
        secret.write_text(secrets.token_urlsafe(24) + "\n")
        secret.chmod(0o600)
        pwfile = self.folder / ".initdb-password"
        shutil.copyfile(secret, pwfile)
        self._own(pwfile)
        self.log.touch()
        self._own(self.log)
        self.data.mkdir(mode=0o700, exist_ok=True)
        self._own(self.data)
        try:
            self._run(
                "initdb",
                "--pgdata",
                str(self.data),
                "--username",
                SUPERUSER,
                "--pwfile",
                str(pwfile),
                "--auth",
                "scram-sha-256",
                "--encoding",
                "UTF8",
                "--locale",
                "C",
            )
        finally:
            pwfile.unlink()
        return True

    def running(self) -> bool:
        if not (self.data / "PG_VERSION").is_file():
            return False
        return (
            subprocess.run(
                [str(self.bindir / "pg_ctl"), "status", "--pgdata", str(self.data)],
                capture_output=True,
                check=False,
                **({"user": self.account.pw_uid} if self.account else {}),
            ).returncode
            == 0
        )

    def start(self, port: int) -> None:
        """Start the cluster on ``127.0.0.1:port`` (TCP only, no socket file) and wait until it accepts."""
        options = f"-p {port} -c listen_addresses=127.0.0.1 -c unix_socket_directories=''"
        self._run("pg_ctl", "start", "--wait", "-D", str(self.data), "-l", str(self.log), "-o", options)
        self.port = port

    def stop(self) -> None:
        """Stop the cluster (fast: open sessions are ended), if it runs."""
        if self.running():
            self._run("pg_ctl", "stop", "--wait", "--mode", "fast", "--pgdata", str(self.data))

    def create_database(self, name: str) -> None:
        """``CREATE DATABASE name`` unless it exists."""
        import psycopg2

        conn = psycopg2.connect(
            host="127.0.0.1", port=self.port, user=SUPERUSER, password=self.password, dbname="postgres"
        )
        try:
            conn.autocommit = True
            with conn.cursor() as cur:
                cur.execute("SELECT 1 FROM pg_database WHERE datname = %s", (name,))
                if cur.fetchone() is None:
                    cur.execute(f'CREATE DATABASE "{name}"')
        finally:
            conn.close()

    def uri(self, database: str) -> str:
        """The SQLAlchemy URI of ``database`` (without the password: give it as ``PGPASSWORD``)."""
        return f"postgresql+psycopg2://{SUPERUSER}@127.0.0.1:{self.port}/{database}"
