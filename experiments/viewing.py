"""Looking at a recorded run in Rerun: the .rrd derived beside the recording when missing or
older, then the ``rerun`` program (the one on ``PATH``, else the one installed beside this
Python) opened on it (``--spawn``) or serving it to a browser (``--serve-web``).

A headless host serves; a laptop reaches it through an SSH tunnel of both ports (the web
viewer's HTTP port and the gRPC port its page connects to), both bound to loopback by default.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from icarus.errors import IcarusError

MCAP_NAME, RRD_NAME = "run.mcap", "run.rrd"
SPAWN_GRACE = 1.0  # [s] a viewer that exits with an error this soon is reported


class ViewError(IcarusError):
    """The run cannot be shown (no recording, no rerun program, a bad port)."""


def recording_path(path: Path) -> Path:
    """A run folder's ``run.mcap``; any other path as it is."""
    if path.is_dir():
        mcap = path / MCAP_NAME
        if mcap.exists() or mcap.is_symlink():
            return mcap
        raise ViewError(f"{path}: a directory without {MCAP_NAME} (expected a run folder or a "
                        "recording file)")
    return path


def derived_rrd(mcap: Path) -> Path:
    """``RUN/run.rrd`` for ``RUN/run.mcap``; ``X.rrd`` beside any other recording ``X``."""
    return mcap.with_name(RRD_NAME) if mcap.name == MCAP_NAME else mcap.with_suffix(".rrd")


def fresh_rrd(mcap: Path) -> Path:
    """The derived .rrd, (re)written from the recording when missing or older than it."""
    rrd = derived_rrd(mcap)
    try:
        fresh = rrd.is_file() and rrd.stat().st_mtime_ns >= mcap.stat().st_mtime_ns
    except OSError:
        fresh = False
    if not fresh:
        # deferred: rerun (heavy), only when a view is wanted
        from .rrd import mcap_to_rrd  # rerun's logging side, only when a view is wanted

        print(f"deriving {rrd} from {mcap}", file=sys.stderr)
        mcap_to_rrd(mcap, rrd)
    return rrd


def rerun_program() -> str:
    found = shutil.which("rerun")
    if found:
        return found
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    raise ViewError("no rerun program on PATH nor beside this Python (pip install rerun-sdk)")


def web_url(web_port: int, grpc_port: int, host: str = "localhost") -> str:
    proxy = quote(f"rerun+http://{host}:{grpc_port}/proxy", safe="")
    return f"http://{host}:{web_port}/?url={proxy}"


def _port(name: str, value: int) -> int:
    if not 1 <= value <= 65535:
        raise ViewError(f"{name} {value}: a port is 1..65535")
    return value


def start_viewer(args: list[str], alternative: str = "--serve-web",
                 env: dict[str, str] | None = None) -> subprocess.Popen:
    """``rerun ARGS`` in its own session (not waited for); a :class:`ViewError` if it exits
    with an error within :data:`SPAWN_GRACE` (a viewer without a display does), with the
    viewer's own error line. Its output goes to an unnamed temporary file (gone with it)."""
    log = tempfile.TemporaryFile()  # noqa: SIM115 - the child keeps it; closed here
    try:
        proc = subprocess.Popen([rerun_program(), *args], stdin=subprocess.DEVNULL,
                                stdout=log, stderr=log, start_new_session=True, env=env)
        try:
            code = proc.wait(SPAWN_GRACE)
        except subprocess.TimeoutExpired:
            code = None
        if code:
            log.seek(0)
            why = _error_line(log.read(1 << 16).decode(errors="replace"))
            raise ViewError(f"rerun exited with status {code}{': ' + why if why else ''} "
                            f"(no display? try {alternative})")
    finally:
        log.close()
    return proc


_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _error_line(text: str) -> str:
    """The viewer's own reason: its last line saying ``Error``, without colour codes."""
    lines = [_ANSI.sub("", line).strip() for line in text.splitlines()]
    found = [line for line in lines if "error" in line.lower()]
    return found[-1][:300] if found else ""


def spawn(rrd: Path) -> int:
    """Start the native viewer on ``rrd`` (not waited for)."""
    proc = start_viewer([str(rrd)])
    print(f"Rerun viewer on {rrd} (pid {proc.pid})")
    return 0


def live_viewer(mode: str, bind: str = "127.0.0.1", web_port: int = 9090,
                grpc_port: int = 9876) -> str:
    """Start a viewer a run streams to while it runs: ``spawn`` (the native viewer) or
    ``serve-web`` (a web viewer and its gRPC server, left running after the run); the gRPC
    address to connect to. One line on stdout says where to look."""
    grpc = _port("viewer grpc port", grpc_port)
    if mode == "spawn":
        proc = start_viewer(["--port", str(grpc)], alternative="viewer=serve-web")
        print(f"streaming the run live to the Rerun viewer (pid {proc.pid})", flush=True)
    elif mode == "serve-web":
        web = _port("viewer web port", web_port)
        env = dict(os.environ, RUST_LOG=os.environ.get("RUST_LOG", "warn"))
        proc = start_viewer(["--serve-web", "--bind", bind, "--port", str(grpc),
                             "--web-viewer-port", str(web)], alternative="viewer=spawn", env=env)
        print(f"streaming the run live: open {web_url(web, grpc)} (from a laptop: ssh -L "
              f"{web}:localhost:{web} -L {grpc}:localhost:{grpc} {socket.gethostname()}); "
              f"the server keeps running after the run (kill {proc.pid} stops it)", flush=True)
    else:
        raise ViewError(f"viewer={mode}: expected none, spawn or serve-web")
    return f"rerun+http://127.0.0.1:{grpc}/proxy"


def serve_web(rrd: Path, bind: str, web_port: int, grpc_port: int) -> int:
    """Serve ``rrd`` to browsers until Ctrl-C or SIGTERM (which stop the server too)."""
    web, grpc = _port("--web-port", web_port), _port("--grpc-port", grpc_port)
    cmd = [rerun_program(), "--serve-web", "--bind", bind, "--port", str(grpc),
           "--web-viewer-port", str(web), str(rrd)]
    env = dict(os.environ, RUST_LOG=os.environ.get("RUST_LOG", "warn"))
    # Its own process group: the pip ``rerun`` is a Python wrapper around the binary, and
    # stopping the group stops both.
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env, start_new_session=True)
    print(f"serving {rrd}\n  open {web_url(web, grpc)}\n"
          f"  from a laptop: ssh -L {web}:localhost:{web} -L {grpc}:localhost:{grpc} "
          f"{socket.gethostname()}  then open the same address there\n  Ctrl-C stops",
          flush=True)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return proc.wait()
    except KeyboardInterrupt:
        return 0
    finally:
        signal.signal(signal.SIGTERM, previous)
        _stop(proc)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server's process group (the wrapper and the binary it started)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            proc.poll()
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.05)


def view(args: argparse.Namespace) -> int:
    """``replay.py RUN --spawn`` / ``--serve-web``."""
    rrd = fresh_rrd(args.mcap)
    if args.spawn:
        return spawn(rrd)
    return serve_web(rrd, args.bind, args.web_port, args.grpc_port)
