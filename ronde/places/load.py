"""Reading a place network from YAML (docs/files.md §2), refusing anything wrong with every
diagnostic at once, each naming file, line, column and the dotted field: the passes of
ronde.yamlcheck (bounds, positions, the model's types, positive radii, speeds, lengths and
sigmas), then the network's own rules: routes and regions name known places, walls of two
or more points, no route given twice, every place reachable both ways; then its geometry
(ronde.places.geometry: the robot fits where it is sent) and the checks a caller adds
(ronde.supervisor.drivable's, through load_building), reported alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import msgspec
import networkx as nx
from ruamel.yaml.comments import CommentedMap

from ronde.diagnostics import InvalidInput, did_you_mean, read_input
from ronde.places.geometry import Check, geometry_faults
from ronde.places.graph import build_graph, unreachable_places
from ronde.places.model import Beacon, Place, PlaceNetwork, Route
from ronde.robot import RobotConfig
from ronde.yamlcheck import MAX_BYTES, Source, document

POSITIVE = {(Place, "radius"), (Route, "speed"), (Route, "length"), (Beacon, "sigma")}


def load_network(path: Path, checks: Sequence[Check] = ()) -> PlaceNetwork:
    """Read and validate the place network in the YAML file at `path`, with `checks` too."""
    return parse_network(read_input(path, MAX_BYTES), str(path), checks)


def parse_network(text: str, file: str, checks: Sequence[Check] = ()) -> PlaceNetwork:
    """Validate the place network written in `text`, its geometry and what `checks` find;
    `file` names it in diagnostics."""
    root = document(
        text,
        file,
        CommentedMap,
        "a mapping with name and places",
        empty="a place network (a mapping with name and places)",
    )
    source = _NetworkSource(file, POSITIVE)
    data = source.plain(root, ())
    source.check(data, PlaceNetwork, ())
    source.references(data)
    if source.diagnostics:
        raise InvalidInput(source.diagnostics)
    network = msgspec.convert(data, PlaceNetwork, strict=True)
    source.connected(network)
    robot = RobotConfig()
    for check in (geometry_faults, *checks):
        for fault in check(network, robot, source.line):
            source.report(fault.field, fault.message, key=True)
    if source.diagnostics:
        raise InvalidInput(source.diagnostics)
    return network


class _NetworkSource(Source):
    """A place-network file: its positions and diagnostics, and the network's own rules."""

    def references(self, data: dict) -> None:
        """Routes and regions name known places; walls have two points; no route twice."""
        places = data.get("places")
        if not isinstance(places, dict):
            return
        if not places:
            self.report(("places",), "a building needs at least one place")
        names = dict.fromkeys(str(name) for name in places)  # ordered, for suggestions
        routes = data.get("routes")
        edges: dict[tuple[str, str], int] = {}
        for index, route in enumerate(routes if isinstance(routes, list) else []):
            if isinstance(route, dict):
                self._route(index, route, names, edges)
        regions = data.get("regions")
        for region, members in (regions if isinstance(regions, dict) else {}).items():
            for index, member in enumerate(members if isinstance(members, list) else []):
                if isinstance(member, str) and member not in names:
                    self.report(
                        ("regions", str(region), index),
                        f"region {region!r} names unknown place {member!r}"
                        f"{did_you_mean(member, names, list_known=False)}",
                    )
        walls = data.get("walls")
        for index, wall in enumerate(walls if isinstance(walls, list) else []):
            if isinstance(wall, list) and len(wall) < 2:
                self.report(("walls", index), f"a wall needs at least two points, got {len(wall)}")

    def _route(
        self, index: int, route: dict, names: dict[str, None], edges: dict[tuple[str, str], int]
    ) -> None:
        ends = [route.get("from"), route.get("to")]
        known = True
        for end, name in zip(("from", "to"), ends, strict=True):
            if isinstance(name, str) and name not in names:
                known = False
                hint = did_you_mean(name, names, list_known=False)
                self.report(("routes", index, end), f"route {end} unknown place {name!r}{hint}")
        start, stop = ends
        if not (known and isinstance(start, str) and isinstance(stop, str)):
            return
        if start == stop:
            self.report(("routes", index, "to"), f"route from {start!r} leads back to itself")
            return
        oneway = route.get("oneway", False)
        for edge in [(start, stop)] + ([] if oneway is True else [(stop, start)]):
            first = edges.setdefault(edge, index)
            if first != index:
                self.report(
                    ("routes", index),
                    f"route {edge[0]} -> {edge[1]} is already given by routes[{first}]",
                )
                return

    def connected(self, network: PlaceNetwork) -> None:
        """Every place reachable from the first place and able to return to it."""
        cut_off = unreachable_places(network)
        if not cut_off:
            return
        graph = build_graph(network)
        first = next(iter(network.places))
        for name in cut_off:
            there = nx.has_path(graph, first, name)
            back = nx.has_path(graph, name, first)
            if not there and not back:
                problem = f"cannot be reached from {first!r} nor lead back to it"
            elif not there:
                problem = f"cannot be reached from {first!r}"
            else:
                problem = f"has no way back to {first!r}"
            self.report(("places", name), f"place {name!r} {problem} by the routes", key=True)
