"""The map picture: a PNG on disk, and an Axes showing every part of the network."""

from __future__ import annotations

import struct
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Polygon

from ronde.demo import DEMO_BUILDING
from ronde.places.draw import (
    CLOSED_DOOR_COLOUR,
    DPI,
    OPEN_DOOR_COLOUR,
    draw_map,
    draw_network,
)
from ronde.places.load import load_network
from ronde.places.model import Beacon, Door, Place, PlaceNetwork, Procedure, Route

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

DEMO = load_network(DEMO_BUILDING)

TINY = PlaceNetwork(
    name="tiny",
    places={
        "a": Place(x=1.0, y=1.0),
        "b": Place(x=4.0, y=1.0, heading=90.0),
        "c": Place(x=4.0, y=3.0),
    },
    routes=[
        Route(from_="a", to="b"),
        Route(from_="b", to="c", procedure=Procedure.clothoid, oneway=True),
        Route(from_="c", to="a", procedure=Procedure.follow_wall, oneway=True),
    ],
    regions={"corner": ["b", "c"]},
    walls=[[(0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0), (0.0, 0.0)]],
    doors={"shut": Door(segment=((2.0, 4.0), (3.0, 4.0)), open=False)},
    beacons={"b1": Beacon(x=5.0, y=2.0)},
)


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk, after checking its signature."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def drawn(network: PlaceNetwork) -> Axes:
    ax = Figure().add_subplot()
    draw_map(ax, network)
    return ax


def by_kind(ax: Axes, kind: str) -> dict[str, object]:
    """The artists whose gid is `kind:<name>`, by name."""
    artists = [*ax.lines, *ax.patches, *ax.texts]
    prefix = f"{kind}:"
    return {
        a.get_gid()[len(prefix) :]: a for a in artists if (a.get_gid() or "").startswith(prefix)
    }


def test_demo_picture_is_a_png_of_plausible_size(tmp_path: Path):
    out = tmp_path / "nested" / "dir" / "map.png"
    draw_network(DEMO, out)
    width, height = png_size(out)
    # a 30 x 15 m floor, wider than tall, some 14 x 7 inches at DPI
    assert 10 * DPI <= width <= 20 * DPI
    assert 5 * DPI <= height <= 12 * DPI
    assert width > height
    assert out.stat().st_size > 50_000


def test_tiny_picture_is_a_png(tmp_path: Path):
    out = tmp_path / "tiny.png"
    draw_network(TINY, out)
    width, height = png_size(out)
    assert width >= 5 * DPI and height >= 4 * DPI


def test_network_without_walls_or_routes_still_draws(tmp_path: Path):
    bare = PlaceNetwork(name="bare", places={"only": Place(x=0.0, y=0.0)})
    out = tmp_path / "bare.png"
    draw_network(bare, out)
    assert png_size(out)[0] > 0


def test_demo_map_shows_every_part_of_the_network():
    ax = drawn(DEMO)
    assert len(by_kind(ax, "wall")) == len(DEMO.walls)
    assert set(by_kind(ax, "door")) == set(DEMO.doors)
    assert set(by_kind(ax, "place")) == set(DEMO.places)
    assert set(by_kind(ax, "place-radius")) == set(DEMO.places)
    assert {t.get_text() for t in by_kind(ax, "place-label").values()} == set(DEMO.places)
    assert set(by_kind(ax, "route")) == {f"{r.from_}->{r.to}" for r in DEMO.routes}
    assert set(by_kind(ax, "region")) == set(DEMO.regions)
    assert {t.get_text() for t in by_kind(ax, "region-label").values()} == set(DEMO.regions)
    assert set(by_kind(ax, "beacon")) == set(DEMO.beacons)
    assert {t.get_text() for t in by_kind(ax, "beacon-label").values()} == set(DEMO.beacons)
    assert ax.get_title() == DEMO.name
    assert ax.get_aspect() == 1.0


def test_map_draws_each_kind_of_thing_in_its_own_style():
    ax = drawn(TINY)
    (wall,) = by_kind(ax, "wall").values()
    assert isinstance(wall, Line2D) and wall.get_linewidth() >= 2.5
    door = by_kind(ax, "door")["shut"]
    assert door.get_color() == CLOSED_DOOR_COLOUR and door.get_linestyle() == "-"
    assert by_kind(ax, "door-label")["shut"].get_text() == "shut (closed)"
    assert isinstance(by_kind(ax, "place-radius")["a"], Circle)
    assert set(by_kind(ax, "place-heading")) == {"b"}
    routes = by_kind(ax, "route")
    assert isinstance(routes["a->b"], Line2D)
    assert {name for name, a in routes.items() if isinstance(a, FancyArrowPatch)} == {
        "b->c",
        "c->a",
    }
    styles = {routes[name].get_linestyle() for name in ("a->b", "b->c", "c->a")}
    assert len(styles) == 3
    region = by_kind(ax, "region")["corner"]
    assert isinstance(region, Polygon)
    for place in (TINY.places["b"], TINY.places["c"]):
        assert region.get_path().contains_point((place.x, place.y))
    assert not region.get_path().contains_point((1.0, 1.0))
    assert by_kind(ax, "beacon")["b1"].get_marker() == "^"


def test_open_doors_are_green_and_dashed():
    ax = drawn(DEMO)
    for door in by_kind(ax, "door").values():
        assert door.get_color() == OPEN_DOOR_COLOUR
        assert door.get_linestyle() == "--"


def test_legend_names_each_kind_of_thing_drawn():
    labels = {t.get_text() for t in drawn(TINY).get_legend().get_texts()}
    assert labels == {
        "wall",
        "door (closed)",
        "place",
        "heading",
        "route (straight)",
        "route (clothoid)",
        "route (follow-wall)",
        "one-way route",
        "beacon",
        "corner",
    }
