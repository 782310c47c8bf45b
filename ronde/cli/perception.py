"""The `perception` command: beacon corrections and unexpected-object events on the bus."""

from __future__ import annotations

from ronde.cli import app, options


@app.command()
@options.node_options
def perception(node: options.NodeOptions, places: options.Places = None) -> None:
    """Run the perception process: position corrections from the building's beacons and
    obstacle and intruder events from the sonars (connects to the hub endpoint)."""
    from ronde.perception.node import serve

    serve(options.network(places), node.robot, node.bus())
