"""Starting ronde's node processes on one loopback zenoh network, and stopping them all.

A node is started either as a `ronde` command of its own (`start`) or forked from the
process that starts it (`fork`): a forked node has every module and every input its parent
already loaded, so it is running in milliseconds instead of the best part of a second of
interpreter start, imports and file reading. The parent must fork before it opens a zenoh
session (zenoh's runtime threads would leave their locks held in the child) or starts a
thread; a forked child is sent SIGTERM if its parent dies. A node started later, once
the parent has a session (a replacement for one that was killed), is `spawn`ed: a fresh
interpreter given the node's work pickled, living as a forked one does. `in_child` runs
any work in a forked child and brings its JSON result back, for a process that forks
more than once.
"""

from __future__ import annotations

import ctypes
import gc
import json
import os
import pickle
import select
import signal
import socket
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ronde.bus import Opened, check_listen

POLL = 0.005  # s between two looks at a forked node that is stopping
PR_SET_PDEATHSIG = 1  # prctl(2): the signal a process gets when its parent dies
PR_SET_NAME = 15  # prctl(2): the process's name


_GIVEN: set[int] = set()  # the ports free_port handed out in this process (and its forks)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now, and that this process has
    not handed out before: one handed out may not be listened on yet (a run's hub opens
    after its sim's port is picked), and the system gives a port it just freed again."""
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.bind(("127.0.0.1", 0))
            port = int(probe.getsockname()[1])
        if port not in _GIVEN:
            _GIVEN.add(port)
            return port


def hub_endpoint(listen: str | None = None) -> str:
    """The endpoint a hub listens on: `listen`, with port 0 (or no `listen`) made a TCP port
    on 127.0.0.1 that nothing listens on right now, so that others can connect to it; one
    that something listens on already is refused (BusError) before any node is started to
    connect to it."""
    if listen is None or listen == "tcp/127.0.0.1:0":
        return f"tcp/127.0.0.1:{free_port()}"
    check_listen(listen)
    return listen


@dataclass
class Forked:
    """A node forked from this process, until it is reaped."""

    pid: int
    returncode: int | None = None
    cpu: float = 0.0  # user + system seconds, once reaped
    peak_mb: float = 0.0  # its largest resident set, once reaped
    pidfd: int | None = None  # readable once it has exited (closed when it is reaped)

    def poll(self) -> int | None:
        """Its exit code once it has exited (reaping it), else None."""
        if self.returncode is None:
            pid, status, usage = os.wait4(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
                self.cpu = usage.ru_utime + usage.ru_stime
                self.peak_mb = usage.ru_maxrss / 1024  # kB on Linux
                if self.pidfd is not None:
                    os.close(self.pidfd)
                    self.pidfd = None
        return self.returncode

    def send_signal(self, signum: int) -> None:
        if self.returncode is None:
            os.kill(self.pid, signum)

    def wait(self, timeout: float) -> int | None:
        """Its exit code once it has exited, waiting up to `timeout` s (woken by its pidfd
        as it exits, where the system has them); None if it is still running."""
        deadline = time.monotonic() + timeout
        while self.poll() is None and (left := deadline - time.monotonic()) > 0:
            if self.pidfd is not None:
                select.select([self.pidfd], [], [], left)
            else:
                time.sleep(min(POLL, left))
        return self.returncode

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


class Launch:
    """Node processes sharing a hub endpoint; on exit each gets SIGTERM, then SIGKILL."""

    def __init__(self, hub: str | None = None, log_dir: Path | None = None) -> None:
        self.hub = hub_endpoint(hub)
        self.log_dir = log_dir
        self.processes: dict[str, subprocess.Popen[bytes] | Forked] = {}

        self.retired: list[tuple[str, subprocess.Popen[bytes] | Forked]] = []  # replaced

    def _log(self, name: str) -> int:
        """A file descriptor for the node's output: its log file, or /dev/null."""
        if self.log_dir is None:
            return os.open(os.devnull, os.O_WRONLY)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        return os.open(self.log_dir / f"{name}.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)

    def spawn(self, name: str, node: Callable[[], None], log: str | None = None) -> None:
        """Run `node()` (picklable) in a fresh interpreter, as `fork` runs it in a child:
        its output in the log `log` (default: the node's name), exit 0 when it returns, 1
        (and the traceback) when it raises, SIGTERM when this process dies."""
        fd = self._log(log or name)
        command = [sys.executable, "-c", "from ronde.launch import spawned; spawned()"]
        try:
            process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=fd, stderr=fd)
        finally:
            os.close(fd)
        assert process.stdin is not None
        with process.stdin:
            process.stdin.write(pickle.dumps((node, os.getpid())))
        self.processes[name] = process

    def retire(self, name: str) -> None:
        """Kill a node (SIGKILL) and reap it, keeping it among the retired: a node that
        is to be replaced, whose end is not the run's."""
        process = self.processes.pop(name, None)
        if process is None:
            return
        process.kill()
        process.wait(timeout=5.0)
        self.retired.append((name, process))

    def send(self, name: str, signum: int) -> None:
        """Send a running node a signal (SIGSTOP, SIGCONT)."""
        process = self.processes.get(name)
        if process is not None and process.poll() is None:
            process.send_signal(signum)

    def start(self, name: str, args: Sequence[str], hub: bool = False) -> subprocess.Popen[bytes]:
        """Start `ronde <args>` listening on the hub (the sim) or connected to it."""
        endpoint = ["--listen", self.hub] if hub else ["--connect", self.hub]
        command = [sys.executable, "-m", "ronde", *args, *endpoint]
        log = self._log(name)
        try:
            process = subprocess.Popen(
                command, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT
            )
        finally:
            os.close(log)
        self.processes[name] = process
        return process

    def fork(self, name: str, node: Callable[[], None]) -> Forked:
        """Run `node()` in a child forked from this process: its output in its log, exit 0
        when it returns, 1 (and the traceback) when it raises."""
        if Opened.session:
            raise RuntimeError(f"{name}: cannot fork a node after a zenoh session was opened")
        log = self._log(name)
        sys.stdout.flush()
        sys.stderr.flush()
        gc.freeze()  # the parent's objects stay shared, untouched by the child's collector
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:
            _name(name)
            _child(node, log, parent)
        os.close(log)
        gc.unfreeze()
        forked = self.processes[name] = Forked(pid, pidfd=_pidfd(pid))
        return forked

    def wait_any(self, timeout: float, also: Sequence[int] = ()) -> None:
        """Wait up to `timeout` s for a forked node to exit or a file descriptor of `also`
        to become readable (without polling: its pidfd, where the system has them)."""
        running = [p for p in self.processes.values() if p.returncode is None]
        fds = [p.pidfd for p in running if isinstance(p, Forked) and p.pidfd is not None]
        if len(fds) < len(running):
            timeout = min(timeout, POLL)  # one it has no pidfd of: look again soon
        select.select([*fds, *also], [], [], timeout)

    def failed(self) -> dict[str, int]:
        """The processes that have already exited, with their exit codes."""
        return {n: p.returncode for n, p in self.processes.items() if p.poll() is not None}

    def usage(self) -> dict[str, dict[str, float]]:
        """The CPU seconds (`cpu_s`) and peak memory (`peak_mb`) of each forked node
        reaped so far."""
        return {
            n: {"cpu_s": p.cpu, "peak_mb": p.peak_mb}
            for n, p in self.processes.items()
            if isinstance(p, Forked) and p.returncode is not None
        }

    def terminate(self) -> None:
        """SIGTERM every process still running."""
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
                process.send_signal(signal.SIGCONT)  # a stopped one hears it

    def stop(self, timeout: float = 3.0) -> dict[str, int]:
        """SIGTERM every process, SIGKILL those still alive after `timeout`; exit codes."""
        self.terminate()
        codes = {}
        deadline = time.monotonic() + timeout
        for name, process in self.processes.items():
            left = max(deadline - time.monotonic(), 0.0)
            try:
                code = process.wait(timeout=left)
            except subprocess.TimeoutExpired:
                code = None
            if code is None:
                process.kill()
                code = process.wait(timeout=timeout)
            codes[name] = code
        return codes

    def __enter__(self) -> Launch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def in_child(work: Callable[[], Any]) -> tuple[int, Any]:
    """Run `work()` in a child forked from this process, its output where this one's goes:
    (its exit code, the JSON value it returned, None unless it returned). A process that
    cannot fork safely (it has opened a zenoh session, or runs other threads: a test
    process, say) spawns a fresh interpreter for it instead, `work` pickled."""
    if Opened.session or _threads() > 1:
        return _spawned(work)
    read, write = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:
        os.close(read)

        def answer() -> None:
            with os.fdopen(write, "wb") as stream:
                stream.write(json.dumps(work()).encode())

        _life(answer, parent)
    os.close(write)
    with os.fdopen(read, "rb") as stream:
        data = stream.read()
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), json.loads(data) if data else None


def _threads() -> int:
    """How many threads this process runs, the Rust ones of a zenoh runtime included."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        import threading

        return threading.active_count()


def _spawned(work: Callable[[], Any]) -> tuple[int, Any]:
    """`in_child` in a spawned interpreter."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_answer, args=(work, send), daemon=True)
    process.start()
    send.close()
    try:
        data = receive.recv()
    except EOFError:
        data = None
    process.join()
    code = process.exitcode if process.exitcode is not None else 1
    return code, json.loads(data) if data else None


def _answer(work: Callable[[], Any], send: Any) -> None:
    """A spawned child's life: send `work()`'s JSON value, or the traceback to stderr."""
    _exit_after(lambda: send.send(json.dumps(work())))


def spawned() -> None:
    """A spawned node's life (`Launch.spawn`): its work and its parent's pid read pickled
    from stdin."""
    node, parent = pickle.loads(sys.stdin.buffer.read())
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    _life(node, parent)


def _child(node: Callable[[], None], log: int, parent: int) -> None:
    """A forked node's whole life: its output to its log, never back into the parent's code."""
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.dup2(log, 1)
    os.dup2(log, 2)
    _life(node, parent)


def _life(work: Callable[[], object], parent: int) -> None:
    """Run `work` as a forked child: signals as a new process has them, SIGTERM when the
    parent dies."""

    def life() -> None:
        for signum in (signal.SIGTERM, signal.SIGINT):
            signal.signal(signum, signal.SIG_DFL)
        _die_with_parent()
        if os.getppid() != parent:  # it died before the request took
            raise SystemExit(1)
        work()

    _exit_after(life)


def _exit_after(work: Callable[[], object]) -> None:
    """End the child process after `work`: exit 0 when it returns, its code on SystemExit,
    1 and the traceback when it raises."""
    code = 1
    try:
        work()
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def _pidfd(pid: int) -> int | None:
    """A file descriptor readable once the process `pid` has exited (Linux 5.3 on); None
    where the system has none."""
    try:
        return os.pidfd_open(pid)
    except (AttributeError, OSError):
        return None


def _prctl(option: int, value: int | bytes) -> None:
    """prctl(2) where there is one (Linux); elsewhere nothing."""
    try:
        prctl = getattr(ctypes.CDLL(None, use_errno=True), "prctl", None)
    except OSError:
        return
    if prctl is not None:
        prctl(option, value, 0, 0, 0)


def _die_with_parent() -> None:
    """Ask for a SIGTERM when the parent dies."""
    _prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _name(name: str) -> None:
    """Name the process (its `comm`, as ps and /proc show it) for the node it runs."""
    _prctl(PR_SET_NAME, name.encode()[:15])
