"""`ronde check`, `ronde schema` and `ronde show`: the place network a building is described by."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ronde.cli import CommandError, app

PlacesFile = Annotated[
    Path | None,
    typer.Argument(
        help="Place network (YAML); the bundled demo building if omitted.", show_default=False
    ),
]


def _places_file(file: Path | None) -> Path:
    """The file named on the command line, else the bundled demo building."""
    if file is not None:
        return file
    from ronde.demo import DEMO_BUILDING

    return DEMO_BUILDING


@app.command()
def check(file: PlacesFile = None) -> None:
    """Validate a place network and summarise it."""
    from rich.console import Console
    from rich.table import Table

    from ronde.places.graph import build_graph, is_strongly_connected, total_route_length
    from ronde.supervisor.drivable import load_building

    path = _places_file(file)
    network = load_building(path)
    connected = is_strongly_connected(build_graph(network))
    summary = Table.grid(padding=(0, 2))
    summary.add_column(style="bold")
    summary.add_column()
    summary.add_row("name", network.name)
    summary.add_row("frame", network.frame)
    for part in ("places", "routes", "regions", "walls", "doors", "beacons"):
        summary.add_row(part, str(len(getattr(network, part))))
    summary.add_row("route length", f"{total_route_length(network):.2f} m")
    summary.add_row("strongly connected", "yes" if connected else "no")
    console = Console(highlight=False, soft_wrap=True)
    console.print(f"[green]ok[/green]: {path} is a valid place network")
    console.print(summary)


@app.command()
def schema() -> None:
    """Print the JSON Schema of the place-network format."""
    from ronde.places.schema import place_schema

    typer.echo(json.dumps(place_schema(), indent=2))


@app.command()
def show(
    file: PlacesFile = None,
    out: Annotated[
        Path,
        typer.Option("--out", "-o", help="The picture to write: .png, .svg or .pdf."),
    ] = Path("map.png"),
) -> None:
    """Draw the map of a place network, in the format the extension of --out names."""
    from ronde.places.draw import FORMATS, draw_network
    from ronde.supervisor.drivable import load_building

    if out.suffix.removeprefix(".").lower() not in FORMATS:
        *others, last = (f".{format}" for format in FORMATS)
        can = f"{', '.join(others)} or {last}"
        raise CommandError(f"--out: cannot write {out.name!r}: give a file ending in {can}")
    network = load_building(_places_file(file))
    try:
        draw_network(network, out)
    except OSError as exc:
        raise CommandError(f"cannot write {out}: {exc.strerror or exc}") from None
    typer.echo(f"map of {network.name} written to {out}")
