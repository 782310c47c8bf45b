"""The map picture of a place network: walls, doors, places, routes, regions and beacons.

`draw_map` draws onto an existing Axes so that pictures of a run can draw trajectories on top;
`draw_network` saves the map alone, as PNG, SVG or PDF by the file's extension. Every artist
carries a gid `kind:name` (e.g. `place:dock`, `route:corridor-1->dock`) so that a picture can
be inspected by what it shows.
"""

from __future__ import annotations

import math
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Patch, Polygon

from ronde.places.model import PlaceNetwork, Point, Procedure
from ronde.places.regions import region_outline, ring

WALL_COLOUR = "#222222"
OPEN_DOOR_COLOUR = "#2ca02c"
CLOSED_DOOR_COLOUR = "#d62728"
PLACE_COLOUR = "#102a5c"
ROUTE_COLOUR = "#5b8fd6"
BEACON_COLOUR = "#ff7f0e"
REGION_COLOURS = ("#9467bd", "#17becf", "#bcbd22", "#e377c2", "#8c564b", "#7f7f7f")
ROUTE_STYLES = {
    Procedure.straight: "-",
    Procedure.clothoid: (0, (1.5, 1.5)),
    Procedure.follow_wall: "-.",
}
DPI = 150
FORMATS = ("png", "svg", "pdf")  # what `draw_network` writes, named by the file's extension
AREA_ALPHA = 0.12  # how lightly a region or a place's radius is filled


def figure_size(network: PlaceNetwork) -> tuple[float, float]:
    """Inches for a map of `network`: its longer side 11 in, room for legend and labels."""
    (x0, y0), (x1, y1) = _extent(network)
    scale = 11.0 / max(x1 - x0, y1 - y0)  # inches per metre
    return (x1 - x0) * scale + 3.0, (y1 - y0) * scale + 1.2


def draw_network(network: PlaceNetwork, out: Path) -> None:
    """Save the map of `network` at `out` in the format its extension names (one of
    FORMATS), creating its parent directories."""
    fig = Figure(figsize=figure_size(network), layout="constrained")
    FigureCanvasAgg(fig)  # off-screen: no display needed
    draw_map(fig.add_subplot(), network)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI, format=out.suffix.removeprefix(".").lower())


def draw_map(ax: Axes, network: PlaceNetwork) -> None:
    """Draw the map of `network` onto `ax`: equal aspect, grid, title and legend."""
    _draw_regions(ax, network)
    _draw_walls(ax, network)
    _draw_doors(ax, network)
    _draw_routes(ax, network)
    _draw_places(ax, network)
    _draw_beacons(ax, network)
    (x0, y0), (x1, y1) = _extent(network)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.grid(True, color="#dddddd", linewidth=0.5, zorder=0)
    ax.set_axisbelow(True)
    ax.set_xlabel(f"x [m] ({network.frame})")
    ax.set_ylabel(f"y [m] ({network.frame})")
    ax.set_title(network.name)
    ax.legend(
        handles=_legend_handles(network),
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
        frameon=False,
    )


def _draw_regions(ax: Axes, network: PlaceNetwork) -> None:
    for i, (name, members) in enumerate(network.regions.items()):
        places = [network.places[m] for m in members if m in network.places]
        if not places:
            continue
        colour = REGION_COLOURS[i % len(REGION_COLOURS)]
        hull = region_outline(network, name)
        ax.add_patch(
            Polygon(
                hull, closed=True, **_shaded(colour), linewidth=1.0, zorder=1, gid=f"region:{name}"
            )
        )
        top = max(hull, key=lambda p: (p[1], -p[0]))
        ax.text(
            sum(p.x for p in places) / len(places),
            top[1],
            name,
            color=colour,
            fontsize=9,
            fontweight="bold",
            ha="center",
            va="bottom",
            zorder=6,
            gid=f"region-label:{name}",
        )


def _draw_walls(ax: Axes, network: PlaceNetwork) -> None:
    for i, wall in enumerate(network.walls):
        xs, ys = zip(*wall, strict=True)
        ax.plot(
            xs,
            ys,
            color=WALL_COLOUR,
            linewidth=3.0,
            solid_capstyle="projecting",
            zorder=3,
            gid=f"wall:{i}",
        )


def _draw_doors(ax: Axes, network: PlaceNetwork) -> None:
    for name, door in network.doors.items():
        (ax0, ay0), (bx, by) = door.segment
        ax.plot(
            [ax0, bx],
            [ay0, by],
            color=OPEN_DOOR_COLOUR if door.open else CLOSED_DOOR_COLOUR,
            linestyle=(0, (2, 1.5)) if door.open else "-",
            linewidth=3.0,
            zorder=4,
            gid=f"door:{name}",
        )
        _label(
            ax,
            f"{name} ({'open' if door.open else 'closed'})",
            ((ax0 + bx) / 2, (ay0 + by) / 2),
            (0, -9),
            OPEN_DOOR_COLOUR if door.open else CLOSED_DOOR_COLOUR,
            f"door-label:{name}",
            ha="center",
        )


def _draw_routes(ax: Axes, network: PlaceNetwork) -> None:
    for route in network.routes:
        a, b = network.places.get(route.from_), network.places.get(route.to)
        if a is None or b is None:
            continue
        style = ROUTE_STYLES[route.procedure]
        gid = f"route:{route.from_}->{route.to}"
        if route.oneway:
            ax.add_patch(
                FancyArrowPatch(
                    (a.x, a.y),
                    (b.x, b.y),
                    arrowstyle="-|>",
                    mutation_scale=14,
                    shrinkA=4,
                    shrinkB=6,
                    color=ROUTE_COLOUR,
                    linestyle=style,
                    linewidth=1.5,
                    zorder=2,
                    gid=gid,
                )
            )
        else:
            ax.plot(
                [a.x, b.x],
                [a.y, b.y],
                color=ROUTE_COLOUR,
                linestyle=style,
                linewidth=1.5,
                zorder=2,
                gid=gid,
            )


def _draw_places(ax: Axes, network: PlaceNetwork) -> None:
    for name, place in network.places.items():
        ax.add_patch(
            Circle(
                (place.x, place.y),
                place.radius,
                **_shaded(PLACE_COLOUR),
                linewidth=0.8,
                zorder=2,
                gid=f"place-radius:{name}",
            )
        )
        ax.plot(
            [place.x],
            [place.y],
            "o",
            color=PLACE_COLOUR,
            markersize=4,
            zorder=5,
            gid=f"place:{name}",
        )
        if place.heading is not None:
            h = math.radians(place.heading)
            length = max(place.radius, 0.4)
            ax.add_patch(
                FancyArrowPatch(
                    (place.x, place.y),
                    (place.x + length * math.cos(h), place.y + length * math.sin(h)),
                    arrowstyle="-|>",
                    mutation_scale=8,
                    color=PLACE_COLOUR,
                    linewidth=1.2,
                    zorder=5,
                    gid=f"place-heading:{name}",
                )
            )
        _label(ax, name, (place.x, place.y), (4, 4), PLACE_COLOUR, f"place-label:{name}")


def _draw_beacons(ax: Axes, network: PlaceNetwork) -> None:
    for name, beacon in network.beacons.items():
        ax.plot(
            [beacon.x],
            [beacon.y],
            "^",
            color=BEACON_COLOUR,
            markeredgecolor="#7a3b00",
            markersize=8,
            zorder=5,
            gid=f"beacon:{name}",
        )
        _label(ax, name, (beacon.x, beacon.y), (5, -9), "#7a3b00", f"beacon-label:{name}")


def _legend_handles(network: PlaceNetwork) -> list[Line2D | Patch]:
    """One entry for each kind of thing the map shows."""
    handles: list[Line2D | Patch] = []
    if network.walls:
        handles.append(Line2D([], [], color=WALL_COLOUR, linewidth=3.0, label="wall"))
    states = {door.open for door in network.doors.values()}
    if True in states:
        handles.append(
            Line2D(
                [], [], color=OPEN_DOOR_COLOUR, linestyle=(0, (2, 1.5)), lw=3, label="door (open)"
            )
        )
    if False in states:
        handles.append(Line2D([], [], color=CLOSED_DOOR_COLOUR, lw=3, label="door (closed)"))
    handles.append(
        Line2D([], [], color=PLACE_COLOUR, marker="o", linestyle="", markersize=4, label="place")
    )
    if any(p.heading is not None for p in network.places.values()):
        handles.append(
            Line2D([], [], color=PLACE_COLOUR, marker=">", lw=1.2, markersize=4, label="heading")
        )
    for procedure in sorted({r.procedure for r in network.routes}, key=list(Procedure).index):
        handles.append(
            Line2D(
                [],
                [],
                color=ROUTE_COLOUR,
                linestyle=ROUTE_STYLES[procedure],
                lw=1.5,
                label=f"route ({procedure.value})",
            )
        )
    if any(r.oneway for r in network.routes):
        handles.append(
            Line2D([], [], color=ROUTE_COLOUR, marker=">", lw=1.5, label="one-way route")
        )
    if network.beacons:
        handles.append(
            Line2D(
                [],
                [],
                color=BEACON_COLOUR,
                marker="^",
                markeredgecolor="#7a3b00",
                linestyle="",
                markersize=8,
                label="beacon",
            )
        )
    for i, name in enumerate(network.regions):
        colour = REGION_COLOURS[i % len(REGION_COLOURS)]
        handles.append(Patch(facecolor=colour, edgecolor=colour, alpha=0.25, label=name))
    return handles


def _extent(network: PlaceNetwork) -> tuple[Point, Point]:
    """The bounding box of everything drawn, with a margin of a metre."""
    points: list[Point] = [p for wall in network.walls for p in wall]
    points += [p for door in network.doors.values() for p in door.segment]
    points += [(b.x, b.y) for b in network.beacons.values()]
    points += [p for place in network.places.values() for p in ring(place.x, place.y, place.radius)]
    if not points:
        return (-1.0, -1.0), (1.0, 1.0)
    xs, ys = zip(*points, strict=True)
    return (min(xs) - 1.0, min(ys) - 1.0), (max(xs) + 1.0, max(ys) + 1.0)


def _label(
    ax: Axes, text: str, at: Point, offset: tuple[float, float], colour: str, gid: str, **align: str
) -> None:
    """A name in the map's small type, `offset` points from the point it names."""
    ax.annotate(
        text,
        at,
        xytext=offset,
        textcoords="offset points",
        fontsize=6,
        color=colour,
        zorder=6,
        gid=gid,
        **align,
    )


def _shaded(colour: str) -> dict[str, str | float]:
    """An area's style: edged and lightly filled in its colour."""
    return {"facecolor": colour, "edgecolor": colour, "alpha": AREA_ALPHA}
