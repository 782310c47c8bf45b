"""Starting ronde's node processes on one loopback zenoh network, and stopping them all."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def hub_endpoint(listen: str | None = None) -> str:
    """The endpoint a hub listens on: `listen`, with port 0 (or no `listen`) made a TCP port
    on 127.0.0.1 that nothing listens on right now, so that others can connect to it."""
    if listen is None or listen == "tcp/127.0.0.1:0":
        return f"tcp/127.0.0.1:{free_port()}"
    return listen


class Launch:
    """Node processes sharing a hub endpoint; on exit each gets SIGTERM, then SIGKILL."""

    def __init__(self, hub: str | None = None, log_dir: Path | None = None) -> None:
        self.hub = hub_endpoint(hub)
        self.log_dir = log_dir
        self.processes: dict[str, subprocess.Popen[bytes]] = {}

    def start(self, name: str, args: Sequence[str], hub: bool = False) -> subprocess.Popen[bytes]:
        """Start `ronde <args>` listening on the hub (the sim) or connected to it."""
        endpoint = ["--listen", self.hub] if hub else ["--connect", self.hub]
        command = [sys.executable, "-m", "ronde", *args, *endpoint]
        if self.log_dir is None:
            process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
        else:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            with (self.log_dir / f"{name}.log").open("wb") as log:
                process = subprocess.Popen(
                    command, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT
                )
        self.processes[name] = process
        return process

    def failed(self) -> dict[str, int]:
        """The processes that have already exited, with their exit codes."""
        return {n: p.returncode for n, p in self.processes.items() if p.poll() is not None}

    def stop(self, timeout: float = 3.0) -> dict[str, int]:
        """SIGTERM every process, SIGKILL those still alive after `timeout`; exit codes."""
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
        codes = {}
        for name, process in self.processes.items():
            try:
                codes[name] = process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                process.kill()
                codes[name] = process.wait()
        return codes

    def __enter__(self) -> Launch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
