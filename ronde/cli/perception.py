"""The `perception` command: the composite local model, position corrections from the
building's walls and beacons, and percepts on the bus."""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

import typer

from ronde.cli import app, options


class BeaconForm(StrEnum):
    """What the robot's beacon sensor measures (ronde.perception.beacons)."""

    range_bearing = "range-bearing"
    bearing = "bearing"
    range = "range"


@app.command()
@options.node_options
def perception(
    node: options.NodeOptions,
    places: options.Places = None,
    walls: Annotated[
        bool, typer.Option(help="Correct the pose from sonar readings of the map's walls.")
    ] = True,
    beacons: Annotated[bool, typer.Option(help="Correct the pose from beacon sightings.")] = True,
    beacon_form: Annotated[
        BeaconForm, typer.Option(help="What the beacon sensor measures of a beacon.")
    ] = BeaconForm.range_bearing,
) -> None:
    """Run the perception process: the composite model of the sonar-visible walls, position
    corrections from the building's walls and beacons, route-blocked, door-closed and
    intruder percepts, and the free-distance and near-segment queryables (connects to the
    hub endpoint)."""
    from ronde.perception.node import serve
    from ronde.perception.perceiver import Settings

    settings = Settings(walls=walls, beacons=beacons, beacon_form=beacon_form.value)
    serve(options.network(places), node.robot, node.bus(), settings)
