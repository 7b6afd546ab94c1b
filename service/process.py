"""The service as a subprocess on 127.0.0.1: start, wait until ready, stop.

Used by the live-server tests (``attrition serve``) and the HTTP benchmark (uvicorn with
several workers). The server runs in a session of its own, so that stopping it stops
its workers too, and this checkout's packages come first on its PYTHONPATH."""

from __future__ import annotations

import http.client
import os
import signal
import socket
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HOST = "127.0.0.1"


class ServerError(RuntimeError):
    """A server that exited before it was ready, or did not answer in time."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def healthz(port: int, timeout: float = 2.0) -> bool:
    """True if ``GET /healthz`` on ``port`` answers 200 (an OSError if nothing answers)."""
    conn = http.client.HTTPConnection(HOST, port, timeout=timeout)
    try:
        conn.request("GET", "/healthz")
        return conn.getresponse().status == 200
    finally:
        conn.close()


class ServerProcess:
    """``command`` (which serves on ``port``) started in a subprocess of its own
    session, its stdout and stderr written to ``log_path``; ``env`` added to the
    environment. ``ready_line`` (``{url}`` replaced by :attr:`url`), if given, must be
    in the log before /healthz is trusted, so that another server on the same port
    cannot pass for this one."""

    def __init__(
        self,
        command: Sequence[str],
        port: int,
        log_path: Path,
        env: Mapping[str, str] | None = None,
        ready_line: str | None = None,
    ) -> None:
        self.command = list(command)
        self.port = port
        self.url = f"http://{HOST}:{port}"
        self.log_path = log_path
        self.ready_line = ready_line.format(url=self.url) if ready_line else None
        path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
        full_env = {**os.environ, "PYTHONPATH": path, **(env or {})}
        with open(log_path, "wb") as log:
            self.process = subprocess.Popen(
                self.command,
                cwd=ROOT,
                env=full_env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )

    @property
    def pid(self) -> int:
        return self.process.pid

    def log(self) -> str:
        """What the server has written so far."""
        return self.log_path.read_text(errors="replace")

    def wait_ready(self, timeout: float = 30.0, answers: int = 1) -> bool:
        """True once the server's ready line is in its log (if it has one) and it has
        answered /healthz ``answers`` times (several, for several workers: one still
        starting gets none); False if it exited first (a port taken in the meantime,
        say). Raises ServerError, the server stopped, after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        answered = 0
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                return False
            if self.ready_line is None or self.ready_line in self.log():
                try:
                    if healthz(self.port):
                        answered += 1
                        if answered >= answers:
                            return True
                        continue
                except OSError:
                    pass
            time.sleep(0.05)
        self.stop()
        raise ServerError(
            f"the server on {self.url} did not answer /healthz within {timeout:g} s:\n{self.log()}"
        )

    def stop(self, timeout: float = 15.0) -> int:
        """SIGTERM (uvicorn's graceful shutdown, workers included), then SIGKILL to
        whatever is left of its session after ``timeout`` s; its exit code."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                pass
        try:  # anything of the session left behind (a stuck worker)
            os.killpg(self.process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        return self.process.wait()


def start_server(
    command: Callable[[int], Sequence[str]],
    log_dir: Path,
    env: Mapping[str, str] | None = None,
    ready_line: str | None = None,
    timeout: float = 30.0,
    answers: int = 1,
    attempts: int = 3,
) -> ServerProcess:
    """A ready server: ``command(port)`` on a free port, its log in ``log_dir``; another
    port is tried if another process took the probed one. Raises ServerError."""
    for _ in range(attempts):
        port = free_port()
        server = ServerProcess(command(port), port, log_dir / f"server-{port}.log", env, ready_line)
        if server.wait_ready(timeout, answers):
            return server
        code = server.stop()
        if "address already in use" not in server.log().lower():
            raise ServerError(f"the server exited with {code}:\n{server.log()}")
    raise ServerError(f"no free port for the server in {attempts} attempts")
