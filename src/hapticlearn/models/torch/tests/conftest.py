"""A real PostgreSQL server for the tests of distributed tuning (``postgres_url``, one per session).

Debian's server binaries (``initdb``, ``pg_ctl``) come from ``PATH`` or ``/usr/lib/postgresql/<version>/bin``;
the server listens on a free local TCP port with its unix socket in its own temporary folder, trusts local
connections, and skips durability (``fsync=off``) because it lives for one test session. ``initdb`` refuses
to run as root, so under root (here and in CI) the server runs as the unprivileged user ``nobody`` in a folder
that user owns. Without the binaries the tests that need the server are skipped with that reason.
"""

from __future__ import annotations

import contextlib
import glob
import os
import re
import shutil
import socket
import subprocess
import tempfile
import time
import uuid
from pathlib import Path

import pytest

_SERVER_USER = "nobody"


def _pg_bindir() -> Path | None:
    """The folder of ``initdb`` and ``pg_ctl``: on PATH, else Debian's newest ``/usr/lib/postgresql/*/bin``."""
    found = shutil.which("initdb")
    if found and shutil.which("pg_ctl", path=str(Path(found).resolve().parent)):
        return Path(found).resolve().parent
    candidates = [Path(p) for p in glob.glob("/usr/lib/postgresql/*/bin") if (Path(p) / "initdb").is_file()]
    versions = sorted(candidates, key=lambda p: [int(n) for n in re.findall(r"\d+", p.parent.name)] or [0])
    return versions[-1] if versions else None


def _free_port() -> int:
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _as_server_user() -> dict:
    """subprocess arguments that drop root to ``nobody`` (initdb and postgres refuse root); none otherwise."""
    if os.geteuid() != 0:
        return {}
    import pwd

    user = pwd.getpwnam(_SERVER_USER)
    return {"user": user.pw_uid, "group": user.pw_gid, "extra_groups": [],
            "env": {**os.environ, "HOME": "/tmp", "USER": _SERVER_USER, "LC_ALL": "C"}}


def _run(cmd: list[str], as_user: dict, **kw) -> subprocess.CompletedProcess:
    result = subprocess.run(cmd, capture_output=True, text=True, **as_user, **kw)
    if result.returncode:
        raise RuntimeError(f"{' '.join(cmd[:2])} failed ({result.returncode}): {result.stderr.strip()[-2000:]}")
    return result


@pytest.fixture(scope="session")
def postgres_url():
    """URL ``postgresql://postgres@127.0.0.1:PORT/postgres`` of a server started for this session."""
    pytest.importorskip("psycopg2", reason="psycopg2-binary (the 'hpo' extra) is not installed")
    bindir = _pg_bindir()
    if bindir is None:
        pytest.skip("no PostgreSQL server binaries (initdb, pg_ctl) on PATH or under /usr/lib/postgresql/*/bin; "
                    "install Debian's 'postgresql' package")
    as_user = _as_server_user()
    # The pytest tmp_path of root is closed to 'nobody', so the server gets its own folder in the system temp.
    root = Path(tempfile.mkdtemp(prefix="hapticlearn-pg-"))
    data, sockets = root / "data", root / "socket"
    sockets.mkdir()
    if as_user:
        for path in (root, sockets):
            os.chown(path, as_user["user"], as_user["group"])
    port = _free_port()
    try:
        _run([str(bindir / "initdb"), "-D", str(data), "-U", "postgres", "--auth=trust", "-E", "UTF8",
              "--locale=C", "--no-sync"], as_user, cwd=root)
        options = (f"-p {port} -h 127.0.0.1 -k {sockets} -c fsync=off -c synchronous_commit=off "
                   "-c full_page_writes=off -c max_connections=60")
        _run([str(bindir / "pg_ctl"), "-D", str(data), "-l", str(root / "server.log"), "-o", options,
              "-w", "-t", "60", "start"], as_user, cwd=root)
    except (RuntimeError, OSError) as err:
        log = root / "server.log"
        tail = log.read_text()[-1500:] if log.is_file() else ""
        shutil.rmtree(root, ignore_errors=True)
        raise RuntimeError(f"could not start the test PostgreSQL server: {err}\n{tail}") from None
    try:
        yield f"postgresql://postgres@127.0.0.1:{port}/postgres"
    finally:
        with contextlib.suppress(RuntimeError, OSError):
            _run([str(bindir / "pg_ctl"), "-D", str(data), "-m", "fast", "-w", "-t", "30", "stop"], as_user,
                 cwd=root)
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture
def postgres_db(postgres_url):
    """A fresh, empty database on the session's server for one test; its URL."""
    import psycopg2

    name = f"t_{uuid.uuid4().hex[:12]}"
    conn = psycopg2.connect(postgres_url)
    conn.autocommit = True
    try:
        with conn.cursor() as cur:
            cur.execute(f"CREATE DATABASE {name}")
    finally:
        conn.close()
    yield postgres_url.rsplit("/", 1)[0] + f"/{name}"
    conn = psycopg2.connect(postgres_url)
    conn.autocommit = True
    try:
        with conn.cursor() as cur:
            for _ in range(20):  # workers may still be closing their connections
                try:
                    cur.execute(f"DROP DATABASE IF EXISTS {name} WITH (FORCE)")
                    break
                except psycopg2.Error:
                    time.sleep(0.25)
    finally:
        conn.close()
