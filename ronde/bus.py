"""Zenoh sessions for ronde's nodes: peer mode on explicit loopback endpoints by default.

Defaults, then the user's JSON5 zenoh config file (`--zenoh-config`), then explicit
`--listen` / `--connect` endpoints: each later source overrides the earlier one leaf by leaf.
Peers learn of one another by gossip and link up. A run's members (perception and
supervisor, `member_options`) listen on no endpoint of their own, so they link to the sim,
the run and any watcher but not to one another: ten robots do not make every process
connect to every other. The nodes of a run look for their endpoints every few
milliseconds while those come up.
"""

from __future__ import annotations

import errno
import json
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import json5
import zenoh

DEFAULT_PORT = 7447
HUB_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"
ANY_LOOPBACK = "tcp/127.0.0.1:0"
RETRY = 1.0  # s: the longest a session waits between two tries to connect to an endpoint
EAGER_RETRY = 0.02  # s: the same, for a session whose endpoints are starting too
EAGER_DELAY_MS = 0  # ms an eager session's opening waits for its links (zenoh's default: 500)
REFUSED_AFTER = 2.0  # s a listening endpoint may leave a waiting session unlinked
LOOK_EVERY = 0.5  # s between two looks at whether a waiting session is linked


class BusError(Exception):
    """A zenoh configuration or endpoint the user gave that cannot be used."""


class Opened:
    """Whether this process has opened a zenoh session: from then on zenoh's runtime
    threads hold locks a forked child would inherit held (ronde.launch forks before)."""

    session = False


@dataclass(frozen=True)
class BusOptions:
    """Where a node's session listens and connects, and the user's zenoh config file."""

    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    config_file: Path | None = None
    multicast: bool = False
    listening: bool = True  # False: no endpoint of its own, it only links to others'
    eager: bool = False  # its endpoints are starting as it does: look for them often
    defaulted: frozenset[str] = frozenset()  # "listen", "connect": ronde's, not the user's


def _defaulted(**given: tuple[str, ...]) -> frozenset[str]:
    """The endpoint lists not given, which take ronde's defaults unless a config file
    names its own."""
    return frozenset(name for name, endpoints in given.items() if not endpoints)


def hub_options(
    listen: tuple[str, ...] = (), connect: tuple[str, ...] = (), config_file: Path | None = None
) -> BusOptions:
    """Options for the node others connect to (the sim): listens on the hub endpoint."""
    return BusOptions(
        listen=listen or (HUB_ENDPOINT,),
        connect=connect,
        config_file=config_file,
        defaulted=_defaulted(listen=listen),
    )


def peer_options(
    listen: tuple[str, ...] = (),
    connect: tuple[str, ...] = (),
    config_file: Path | None = None,
    eager: bool = False,
) -> BusOptions:
    """Options for a node that joins the hub: any loopback port, connects to the hub;
    `eager`, it tries every EAGER_RETRY s until the hub is up (a watcher or a recorder
    waiting for a run, which hears it from its first tick so)."""
    return BusOptions(
        listen=listen or (ANY_LOOPBACK,),
        connect=connect or (HUB_ENDPOINT,),
        config_file=config_file,
        eager=eager,
        defaulted=_defaulted(listen=listen, connect=connect),
    )


def run_options(
    listen: tuple[str, ...], connect: tuple[str, ...], config_file: Path | None = None
) -> BusOptions:
    """Options for the run process and its sim: listening on `listen`, linked to
    `connect` as soon as it is up; a secure run's role gives its `config_file`."""
    return BusOptions(listen=listen, connect=connect, config_file=config_file, eager=True)


def member_options(connect: tuple[str, ...], config_file: Path | None = None) -> BusOptions:
    """Options for a run's member (perception, supervisor): linked to `connect` (the sim
    and the run) as soon as they are up, listening on no endpoint of its own, so that the
    members do not link to one another (peers learn of one another by gossip)."""
    return BusOptions(connect=connect, config_file=config_file, listening=False, eager=True)


def _insert(config: zenoh.Config, tree: dict[str, Any], prefix: str = "") -> None:
    """Insert `tree` into `config` leaf by leaf, where the config already has that object."""
    for key, value in tree.items():
        path = f"{prefix}/{key}" if prefix else key
        try:
            current = json.loads(config.get_json(path))
        except Exception:
            current = None
        if isinstance(value, dict) and value and isinstance(current, dict):
            _insert(config, value, path)
            continue
        try:
            config.insert_json5(path, json.dumps(value))
        except Exception as exc:
            raise BusError(f"zenoh config {path} = {json.dumps(value)}: {exc}") from None


def _read_config_file(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BusError(f"{path}: cannot read zenoh config: {exc}") from None
    try:
        tree = json5.loads(text)
    except ValueError as exc:
        raise BusError(f"{path}: not valid JSON5: {exc}") from None
    if not isinstance(tree, dict):
        raise BusError(f"{path}: a zenoh config must be a JSON5 object")
    return tree


def zenoh_config(options: BusOptions) -> zenoh.Config:
    """The zenoh Config for these options (docs/wire.md §1: peer, loopback, no multicast)."""
    tree = _read_config_file(options.config_file) if options.config_file is not None else {}
    options = resolved(options, tree)
    config = zenoh.Config()
    retry = {"period_init_ms": 100, "period_max_ms": int(RETRY * 1000)}
    scouting: dict[str, Any] = {"multicast": {"enabled": options.multicast}}
    if options.eager:  # its endpoints are starting too: look often, and do not wait for
        # them at the opening (a run's nodes retry what they ask until it is answered)
        retry = {
            "period_init_ms": 5,
            "period_max_ms": int(EAGER_RETRY * 1000),
            "period_increase_factor": 2,
        }
        scouting["delay"] = EAGER_DELAY_MS
    _insert(config, {"mode": "peer", "scouting": scouting, "connect": {"retry": retry}})
    _insert(config, tree)
    endpoints = {"listen": options.listen, "connect": options.connect}
    chosen = {k: list(v) for k, v in endpoints.items() if v}
    if not options.listening:
        chosen["listen"] = []
    _insert(config, {k: {"endpoints": v} for k, v in chosen.items()})
    return config


def authenticated(options: BusOptions) -> bool:
    """Whether the config file gives the session credentials to prove (a secure network's,
    whose access control lets subscribers hear per node prefix only)."""
    if options.config_file is None:
        return False
    tree = _read_config_file(options.config_file)
    try:
        return bool(tree["transport"]["auth"]["usrpwd"]["user"])
    except (KeyError, TypeError):
        return False


def resolved(options: BusOptions, tree: dict[str, Any] | None = None) -> BusOptions:
    """The options with each default endpoint list replaced by the one the config file
    (read into `tree`, else from its file) names, if it names one."""
    if tree is None:
        tree = _read_config_file(options.config_file) if options.config_file is not None else {}
    named = {}
    for which in options.defaulted:
        section = tree.get(which)
        endpoints = section.get("endpoints") if isinstance(section, dict) else None
        if isinstance(endpoints, list):
            named[which] = tuple(str(endpoint) for endpoint in endpoints)
    return replace(options, defaulted=options.defaulted - set(named), **named)


@contextmanager
def open_session(options: BusOptions) -> Iterator[zenoh.Session]:
    """An open zenoh session, always closed on exit (an open one hangs Python's exit)."""
    Opened.session = True
    try:
        session = zenoh.open(zenoh_config(options))
    except BusError:
        raise
    except Exception as exc:
        raise BusError(_unopened(resolved(options), str(exc))) from None
    try:
        yield session
    finally:
        session.close()


def _in_use(endpoints: str) -> str:
    return (
        f"cannot listen on {endpoints}: the address is in use "
        "(by another ronde run, sim or replay?); choose another with --listen ENDPOINT"
    )


def check_listen(endpoint: str) -> None:
    """Refuse a TCP endpoint to listen on that something already listens on (BusError),
    before any process is started to link to it: it would link to whatever holds it. Other
    endpoints are left to zenoh."""
    locator = endpoint.split("#")[0].split("?")[0]
    if not locator.startswith("tcp/"):
        return
    host, _, port = locator[len("tcp/") :].rpartition(":")
    if not port.isdigit() or int(port) == 0:
        return
    family = socket.AF_INET6 if host.startswith("[") else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as zenoh: past TIME_WAIT
        try:
            probe.bind((host.strip("[]"), int(port)))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise BusError(_in_use(endpoint)) from None


def _unopened(options: BusOptions, error: str) -> str:
    """Why a session did not open, in the user's terms: an endpoint to listen on that
    something else holds is named, with the option that picks another."""
    if "Address already in use" in error:
        taken = [endpoint for endpoint in options.listen if endpoint in error]
        return _in_use(", ".join(taken or options.listen))
    if "Unable to connect to any of" in error:  # a client's session, which must link
        return f"no zenoh session: {unlinked(options)}"
    return f"cannot open zenoh session: {error.split(' at /')[0]}"  # not zenoh's source line


def linked(session: zenoh.Session) -> bool:
    """Whether the session is linked to another (a peer, or a client's router or peer)."""
    info = session.info
    return bool(list(info.peers_zid()) or list(info.routers_zid()))


def unlinked(options: BusOptions) -> str:
    """Why a session of these options linked to nothing, endpoint by endpoint."""
    options = resolved(options)
    return "; ".join(_unlinked(endpoint, options) for endpoint in options.connect)


class Refusal:
    """Tells a session that waits for its endpoints (a watcher, a recorder) that one of them
    refuses it: they accept TCP connections, yet it has linked to nothing for REFUSED_AFTER s."""

    def __init__(self, session: zenoh.Session, options: BusOptions) -> None:
        self.session = session
        self.options = resolved(options)
        self.since: float | None = None  # when it was first seen refused
        self.looked = 0.0

    def check(self) -> None:
        """A BusError once the session has been refused for REFUSED_AFTER s."""
        now = time.monotonic()
        if now < self.looked + LOOK_EVERY:
            return
        self.looked = now
        if linked(self.session) or not any(_listening(e) for e in self.options.connect):
            self.since = None
            return
        self.since = self.since if self.since is not None else now
        if now - self.since >= REFUSED_AFTER:
            raise BusError(f"linked to nothing: {unlinked(self.options)}")


def _unlinked(endpoint: str, options: BusOptions) -> str:
    """Why a session could not link to `endpoint`: nothing listens there, or what listens
    refused the session (its credentials, when the network asks for some)."""
    if not _listening(endpoint):
        return f"nothing listens on {endpoint} (is the run started?)"
    if options.config_file is None:
        return (
            f"{endpoint} refused the session; it asks for credentials (a secure run's are in "
            "its OUT/secure/: --zenoh-config OUT/secure/viewer.json5)"
        )
    return (
        f"{endpoint} refused the credentials of --zenoh-config {options.config_file} "
        "(wrong, or not this run's)"
    )


def _listening(endpoint: str) -> bool:
    """Whether a TCP connection to the host and port of `endpoint` is accepted."""
    address = endpoint.split("/", 1)[-1].split("#")[0].split("?")[0]
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=1.0):
            return True
    except (OSError, ValueError):
        return False
