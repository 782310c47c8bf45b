"""The place network as a directed graph for planning (paper §2.2): a node per place, an
edge per direction a route can be travelled, weighted by length and travel time."""

from __future__ import annotations

import networkx as nx

from ronde.places.model import PlaceNetwork


def build_graph(network: PlaceNetwork) -> nx.DiGraph:
    """Places as nodes (x, y, heading, radius, surveillance); routes as edges both ways
    unless one-way (length, speed, time = length / speed, procedure, surveillance, route)."""
    graph = nx.DiGraph(name=network.name)
    for name, place in network.places.items():
        graph.add_node(
            name,
            x=place.x,
            y=place.y,
            heading=place.heading,
            radius=place.radius,
            surveillance=place.surveillance,
        )
    for index, route in enumerate(network.routes):
        length = network.route_length(route)
        edge = {
            "length": length,
            "speed": route.speed,
            "time": length / route.speed,
            "procedure": route.procedure,
            "surveillance": route.surveillance,
            "route": index,
        }
        graph.add_edge(route.from_, route.to, **edge)
        if not route.oneway:
            graph.add_edge(route.to, route.from_, **edge)
    return graph


def total_route_length(network: PlaceNetwork) -> float:
    """The length of all routes, each counted once whichever ways it can be travelled."""
    return sum(network.route_length(route) for route in network.routes)


def is_strongly_connected(graph: nx.DiGraph) -> bool:
    """Whether every place can be reached from every other."""
    return graph.number_of_nodes() > 0 and nx.is_strongly_connected(graph)


def unreachable_places(network: PlaceNetwork) -> list[str]:
    """The places the robot cannot both reach from the first place and return from to it."""
    if not network.places:
        return []
    graph = build_graph(network)
    first = next(iter(network.places))
    both_ways = (nx.descendants(graph, first) & nx.ancestors(graph, first)) | {first}
    return [name for name in network.places if name not in both_ways]
