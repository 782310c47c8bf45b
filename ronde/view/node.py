"""The view node: `ronde view`'s zenoh session and web server. It hears every robot's
topics the page draws (ronde.view.state), asks each new run's `run/description` for its
building and every robot's `sim/control` for the clock's pace, and serves on localhost:

- `GET /`: the page (page.html, packaged with ronde);
- `GET /events`: Server-Sent Events: `map` (the building, as each run describes it),
  `state` (the robots, doors and pace, at most every PUSH_EVERY s) and `log` (the event
  log's new lines);
- `GET /state`: the state as one JSON object, for other tools;
- `POST /control`: a SimControl as JSON (`{"op": "pause"}`, `{"op": "speed", "speed": 2}`,
  Content-Type `application/json`), asked of `sim/control` and answered with the SimPace
  the sim (or a replay) gives: 400 for a body that is no SimControl, 503 when nothing
  answers.
"""

from __future__ import annotations

import importlib.resources
import json
import threading
import time
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import zenoh

from ronde import wire
from ronde.diagnostics import InvalidInput
from ronde.pace import refusal
from ronde.places.load import parse_network
from ronde.rebuild import MAX_DESCRIPTION
from ronde.tap import Tap
from ronde.view.state import FOLDED, HEARD, View

HOST = "127.0.0.1"
PORT = 8780
PUSH_EVERY = 0.1  # wall s between two looks for news, per page
ASK_EVERY = 1.0  # wall s between two questions of the pace (and of missing buildings)
ASK_TIMEOUT = 0.5  # s
MAX_BODY = 4096  # bytes of a control request


class Viewer:
    """The view, the lock it is folded under, and the session that feeds and steers it."""

    def __init__(self, session: zenoh.Session, stopping: threading.Event) -> None:
        self.session = session
        self.view = View()
        self.lock = threading.Lock()
        self.stopping = stopping

    def feed(self, tap: Tap) -> None:
        """Fold what the tap hears, asking for the pace and the buildings every ASK_EVERY s,
        until stopped."""
        asked = 0.0
        while not self.stopping.is_set():
            heard = tap.take(PUSH_EVERY) + tap.latest()
            with self.lock:
                for key, payload, _ in heard:
                    self.view.take(key, payload)
                unbuilt = sorted(self.view.unbuilt)
            if time.monotonic() >= asked + ASK_EVERY:
                asked = time.monotonic()
                status, _ = self.control(wire.encode(wire.SimControl(op="status")))
                if status == HTTPStatus.SERVICE_UNAVAILABLE:
                    with self.lock:
                        self.view.paced(None)
                for robot in unbuilt:
                    self._describe(robot)

    def _describe(self, robot: str) -> None:
        """Ask the run flying `robot` for its building."""
        for reply in self.session.get(wire.Keys(robot).run, timeout=ASK_TIMEOUT):
            if reply.ok is None:
                continue
            try:
                told = wire.decode(
                    reply.ok.payload.to_bytes(), wire.RunDescription, limit=MAX_DESCRIPTION
                )
                network = parse_network(told.places.text, told.places.file)
            except (wire.WireError, InvalidInput):
                continue
            with self.lock:
                self.view.described(network)
            return

    def control(self, body: bytes) -> tuple[HTTPStatus, bytes]:
        """Ask `sim/control` with `body` (a SimControl's JSON): the HTTP status and the
        answer."""
        try:
            error = refusal(wire.decode(body, wire.SimControl, limit=MAX_BODY))
        except wire.WireError as exc:
            error = str(exc)
        if error is not None:
            return HTTPStatus.BAD_REQUEST, wire.encode(wire.SimPace(ok=False, error=error))
        for reply in self.session.get(wire.CONTROLS, payload=body, timeout=ASK_TIMEOUT):
            if reply.ok is None:
                continue
            try:
                pace = wire.decode(reply.ok.payload.to_bytes(), wire.SimPace)
            except wire.WireError:
                continue
            if pace.ok:
                with self.lock:
                    self.view.paced(pace)
            status = HTTPStatus.OK if pace.ok else HTTPStatus.BAD_REQUEST
            return status, wire.encode(pace)
        error = "no sim or replay answered sim/control: is a run or a replay on this network?"
        return HTTPStatus.SERVICE_UNAVAILABLE, wire.encode(wire.SimPace(ok=False, error=error))


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    viewer: Viewer


class _Handler(BaseHTTPRequestHandler):
    server: _Server

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: the command's output is the URL and its errors."""

    def do_GET(self) -> None:
        match self.path:
            case "/" | "/index.html":
                page = importlib.resources.files("ronde.view").joinpath("page.html")
                self._send(HTTPStatus.OK, page.read_bytes(), "text/html; charset=utf-8")
            case "/state":
                viewer = self.server.viewer
                with viewer.lock:
                    state = {**viewer.view.snapshot(), "map": viewer.view.map}
                self._send(HTTPStatus.OK, json.dumps(state).encode(), "application/json")
            case "/events":
                self._events()
            case _:
                self._send(HTTPStatus.NOT_FOUND, b"not found: " + self.path.encode(), "text/plain")

    def do_POST(self) -> None:
        if self.path != "/control":
            self._send(HTTPStatus.NOT_FOUND, b"not found: " + self.path.encode(), "text/plain")
            return
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        error = None
        if not 0 <= length <= MAX_BODY:
            error = f"Content-Length: expected 0 to {MAX_BODY} bytes"
        elif self.headers.get_content_type() != "application/json":
            # another site's page in the same browser can post a form, not JSON
            error = "Content-Type: expected application/json"
        if error is not None:
            body = wire.encode(wire.SimPace(ok=False, error=error))
            self._send(HTTPStatus.BAD_REQUEST, body, "application/json")
            return
        status, answer = self.server.viewer.control(self.rfile.read(length))
        self._send(status, answer, "application/json")

    def _send(self, status: HTTPStatus, body: bytes, kind: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _events(self) -> None:
        """The page's stream, until it goes or the viewer stops."""
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        viewer = self.server.viewer
        version = map_version = -1
        seq = 0
        try:
            while not viewer.stopping.is_set():
                view = viewer.view
                out = []
                with viewer.lock:
                    if view.map_version != map_version and view.map is not None:
                        map_version = view.map_version
                        out.append(("map", view.map))
                    if view.version != version:
                        version = view.version
                        out.append(("state", view.snapshot()))
                    lines = view.lines_since(seq)
                if lines:
                    seq = lines[-1]["seq"] + 1
                    out.append(("log", lines))
                for event, data in out:
                    self.wfile.write(f"event: {event}\ndata: {json.dumps(data)}\n\n".encode())
                if out:
                    self.wfile.flush()
                viewer.stopping.wait(PUSH_EVERY)
        except (BrokenPipeError, ConnectionResetError):
            return


def kept_latest(key: str, payload: bytes) -> bool:
    """The topics of which the view needs only the latest sample."""
    return key.split("/", 2)[-1] in FOLDED


def scopes() -> list[str]:
    """The key expressions the view hears: every robot's topics it draws."""
    return [f"{wire.ROOT}/*/{topic}" for topic in HEARD]


def bind(port: int) -> _Server:
    """The view's web server on HOST:`port` (0: any free one), not serving yet; OSError
    if the port cannot be had."""
    return _Server((HOST, port), _Handler)


def serve(viewer: Viewer, server: _Server, tap: Tap, on_ready: Callable[[int], None]) -> None:
    """Serve `viewer` on `server`, fed from `tap`, until the viewer stops; `on_ready(port)`
    once it serves."""
    server.viewer = viewer
    thread = threading.Thread(target=server.serve_forever, name="view-http", daemon=True)
    thread.start()
    try:
        on_ready(server.server_address[1])
        viewer.feed(tap)
    finally:
        viewer.stopping.set()
        server.shutdown()
        server.server_close()
