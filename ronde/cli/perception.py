"""The `perception` command: beacon corrections and unexpected-object events on the bus."""

from __future__ import annotations

from ronde.cli import CommandError, app
from ronde.cli.robot import Connect, Listen, Places, Robot, ZenohConfig, _network, _options


@app.command()
def perception(
    places: Places = None,
    robot: Robot = "r1",
    listen: Listen = None,
    connect: Connect = None,
    zenoh_config: ZenohConfig = None,
) -> None:
    """Run the perception process: position corrections from the building's beacons and
    obstacle and intruder events from the sonars (connects to the hub endpoint)."""
    from ronde.node import Node
    from ronde.perception.core import PerceptionCore
    from ronde.perception.node import PerceptionNode
    from ronde.wire import Keys, WireError

    try:
        Keys(robot)
    except WireError as exc:
        raise CommandError(f"--robot: {exc}") from None
    network = _network(places)
    with Node("perception", robot, _options(False, listen, connect, zenoh_config)) as node:
        PerceptionNode(node, PerceptionCore(network)).run()
