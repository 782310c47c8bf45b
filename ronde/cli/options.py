"""The options ronde's commands share, each defined once: the node options every process
takes (`--robot`, `--listen`, `--connect`, `--zenoh-config`, given to a command as one
NodeOptions by `node_options`), the building and the start place (`--places`, `--start`),
the simulated world (`--seed`, `--world`, `--realtime`, whose factor may be left out),
`--rules`, `--timeout`, `--explain`, `--calibration`, a run's `--listen`, the KEYEXPR a
listener hears, `--foxglove` (whose port may be left out), `--verbose` and `--quiet`, the folder a
command writes into, and what a command makes of them."""

from __future__ import annotations

import functools
import inspect
import socket
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ronde.bus import BusOptions, hub_options, peer_options
from ronde.cli import CommandError
from ronde.diagnostics import did_you_mean

if TYPE_CHECKING:
    from ronde.access import Tls
    from ronde.places.model import PlaceNetwork
    from ronde.wire import Keys

Robot = Annotated[str, typer.Option("--robot", help="Robot namespace: ronde/<robot>/...")]
Listen = Annotated[list[str] | None, typer.Option("--listen", help="Zenoh endpoint to listen on.")]
Connect = Annotated[list[str] | None, typer.Option("--connect", help="Zenoh endpoint to connect.")]
ZenohConfig = Annotated[
    Path | None, typer.Option("--zenoh-config", help="A JSON5 zenoh config file.")
]
Places = Annotated[
    Path | None, typer.Option("--places", help="Place network YAML (default: the demo).")
]
Start = Annotated[str | None, typer.Option("--start", help="Start place (default: the first).")]
MissionStart = Annotated[
    str | None,
    typer.Option(
        "--start", help="Start place (default: the dock on the demo building, else the first)."
    ),
]
Seed = Annotated[int, typer.Option("--seed", min=0, help="Seed of the simulated world.")]
World = Annotated[
    Path | None,
    typer.Option("--world", help="World script: timed doors, boxes and intruders."),
]
Realtime = Annotated[
    float | None,
    typer.Option(
        "--realtime",
        metavar="[FACTOR]",
        help="Pace on the wall clock (default factor 1); lockstep otherwise.",
    ),
]
OPTIONAL_VALUES = {  # options whose value may be left out, and what it then is
    "--realtime": "1",
    "--foxglove": "8765",  # Foxglove's default connection string
}
Foxglove = Annotated[
    int | None,
    typer.Option(
        "--foxglove",
        metavar="[PORT]",
        min=0,
        max=65535,
        help="Serve a live Foxglove WebSocket on localhost (default port 8765; 0: any free one).",
    ),
]
Verbose = Annotated[
    bool, typer.Option("--verbose", "-v", help="Tell every goal's lifecycle and the plan too.")
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but the verdicts.")]
Rules = Annotated[
    list[Path] | None, typer.Option("--rules", help="A folder of your own .clp rule files.")
]
Timeout = Annotated[float, typer.Option("--timeout", help="Seconds to wait for the reply.")]
RunListen = Annotated[
    str | None,
    typer.Option(
        "--listen",
        help="Zenoh endpoint the run listens on, where its nodes, `ronde watch` and `ronde "
        "record` connect (tcp/127.0.0.1:0: any free port).",
    ),
]
KeyExpr = Annotated[
    str | None,
    typer.Argument(
        help="Zenoh key expression to hear (default: all of ronde's, ronde/**).",
    ),
]
Explain = Annotated[
    bool, typer.Option("--explain", help="Print what held back every goal not dispatched.")
]
TlsFile = Annotated[
    Path | None,
    typer.Option(
        help="With --secure and a tls/ --listen endpoint, mutual TLS: the certificate "
        "authority, and the certificate and key (PEM) every process of the run presents.",
    ),
]
CalibrationFile = Annotated[
    Path | None,
    typer.Option("--calibration", help="The robot's calibration file (`ronde calibrate --out`)."),
]


@dataclass(frozen=True)
class NodeOptions:
    """Where a node process is on the bus: its robot's namespace and its zenoh endpoints."""

    robot: str
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    zenoh_config: Path | None = None

    def bus(self, hub: bool = False) -> BusOptions:
        """The session options of a hub (the sim, which others connect to) or of a peer."""
        make = hub_options if hub else peer_options
        return make(self.listen, self.connect, self.zenoh_config)

    def keys(self) -> Keys:
        """The robot's key expressions; a CommandError for a name that cannot be one."""
        from ronde.wire import Keys, WireError

        try:
            return Keys(self.robot)
        except WireError as exc:
            raise CommandError(f"--robot: {exc}") from None


_NODE_OPTIONS = [
    inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=option)
    for name, default, option in (
        ("robot", "r1", Robot),
        ("listen", None, Listen),
        ("connect", None, Connect),
        ("zenoh_config", None, ZenohConfig),
    )
]


def node_options(command: Callable[..., None]) -> Callable[..., None]:
    """`command` given the node options --robot, --listen, --connect and --zenoh-config after
    its own, which it takes as one parameter `node: NodeOptions` (its robot name checked)."""
    own = inspect.signature(command, eval_str=True)
    parameters = [parameter for name, parameter in own.parameters.items() if name != "node"]

    @functools.wraps(command)
    def with_node_options(
        *,
        robot: str,
        listen: list[str] | None,
        connect: list[str] | None,
        zenoh_config: Path | None,
        **given: object,
    ) -> None:
        node = NodeOptions(robot, tuple(listen or ()), tuple(connect or ()), zenoh_config)
        node.keys()
        command(node=node, **given)

    with_node_options.__signature__ = own.replace(parameters=[*parameters, *_NODE_OPTIONS])
    return with_node_options


def tls(
    secure: bool, listen: str, ca: Path | None, cert: Path | None, key: Path | None
) -> Tls | None:
    """The mutual TLS of `--tls-ca`, `--tls-cert` and `--tls-key` (None: none of them); a
    CommandError unless all three are given, readable, with --secure and a tls/ endpoint."""
    from ronde.access import Tls

    given = {"--tls-ca": ca, "--tls-cert": cert, "--tls-key": key}
    if all(path is None for path in given.values()):
        return None
    missing = [name for name, path in given.items() if path is None]
    if missing:
        raise CommandError(f"{', '.join(missing)}: mutual TLS needs all of {', '.join(given)}")
    if not secure:
        raise CommandError("--tls-ca, --tls-cert, --tls-key: they go with --secure")
    if not listen.startswith("tls/"):
        address = listen.split("/", 1)[-1]
        raise CommandError(f"--listen {listen}: mutual TLS needs a tls/ endpoint: tls/{address}")
    for name, path in given.items():
        try:
            pem = path.read_bytes()
        except OSError as exc:
            raise CommandError(f"{name}: cannot read {path}: {exc.strerror or exc}") from None
        if b"-----BEGIN " not in pem:
            raise CommandError(f"{name}: {path}: expected a PEM file (-----BEGIN ...)")
    ca, cert, key = (path.resolve() for path in given.values() if path is not None)
    return Tls(ca, cert, key)


def key_expressions(keyexpr: str | None, default: list[str]) -> list[str]:
    """The key expressions of KEYEXPR (else `default`); a CommandError for one zenoh refuses."""
    import zenoh

    scopes = [keyexpr] if keyexpr is not None else default
    for scope in scopes:
        try:
            zenoh.KeyExpr(scope)
        except Exception as exc:
            why = str(exc).split(" at /")[0]  # zenoh's own source position: not the user's
            raise CommandError(f"key expression {scope!r}: {why}") from None
    return scopes


def network(places: Path | None) -> PlaceNetwork:
    """The place network of `--places`, else the bundled demo building."""
    from ronde.demo import DEMO_BUILDING
    from ronde.supervisor.drivable import load_building

    return load_building(places or DEMO_BUILDING)


def start_place(network: PlaceNetwork, start: str | None) -> str:
    """The place of `--start`, else the network's first; a CommandError for an unknown one."""
    start = start or next(iter(network.places))
    if start not in network.places:
        hint = did_you_mean(start, list(network.places))
        raise CommandError(f"--start: unknown place {start!r} in {network.name}{hint}")
    return start


def mission_start(places: Path | None, network: PlaceNetwork, start: str | None) -> str:
    """Where a mission flown or planned in the building of `--places` starts: the place of
    `--start`, else the demo building's dock or the network's first place."""
    from ronde.demo import DEMO_BUILDING, default_start

    return start_place(network, start or default_start(places or DEMO_BUILDING, network.places))


class Level(IntEnum):
    """How much a command that flies or replays a run tells (ronde.cli.console)."""

    quiet = 0
    normal = 1
    verbose = 2


def console_level(verbose: bool, quiet: bool) -> Level:
    """The level `--verbose` and `--quiet` ask for."""
    if verbose and quiet:
        raise CommandError("--verbose and --quiet: give one of them, not both")
    return Level.verbose if verbose else Level.quiet if quiet else Level.normal


def foxglove_port(port: int | None) -> int | None:
    """The port a live Foxglove WebSocket will listen on: `port`, or a free one for 0;
    refused when something listens on it already."""
    if port is None:
        return None
    from ronde.launch import free_port

    port = port or free_port()
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server will
        try:
            probe.bind(("127.0.0.1", port))
        except OSError as exc:
            raise CommandError(
                f"--foxglove: cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}; "
                "choose another port, or 0 for any free one"
            ) from None
    return port


def with_optional_values(args: Sequence[str]) -> list[str]:
    """The command line `args` with the value of an option of OPTIONAL_VALUES put in where it
    was left out: the option is last, or followed by anything but a number (another option,
    the mission file). Options after `--` are arguments, and left alone."""
    filled: list[str] = []
    for index, arg in enumerate(args):
        if arg == "--":
            return filled + list(args[index:])
        filled.append(arg)
        if arg in OPTIONAL_VALUES:
            following = args[index + 1] if index + 1 < len(args) else None
            if following is None or not _number(following):
                filled.append(OPTIONAL_VALUES[arg])
    return filled


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def out_folder(folder: Path) -> Path:
    """The folder `--out` names, made if it is not there; refused when it cannot be (a file
    of that name, no permission)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CommandError(f"--out: cannot write {folder}: {exc.strerror or exc}") from None
    return folder
