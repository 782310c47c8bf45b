"""The place graph: nodes, edges both ways or one way, lengths, speeds and travel times."""

from __future__ import annotations

import math
from pathlib import Path

import msgspec
import pytest

from ronde.places.graph import (
    build_graph,
    is_strongly_connected,
    total_route_length,
    unreachable_places,
)
from ronde.places.load import load_network
from ronde.places.model import Place, PlaceNetwork, Procedure, Route, Surveillance

PLACES = Path(__file__).parent / "data" / "places"
OFFICE = load_network(PLACES / "office.yaml")
WAREHOUSE = load_network(PLACES / "warehouse.yaml")


def test_nodes_carry_the_places_posture():
    graph = build_graph(OFFICE)
    assert list(graph.nodes) == ["hall", "door-a", "office-1"]
    assert graph.nodes["door-a"] == {
        "x": 6.0,
        "y": 0.0,
        "heading": 90.0,
        "radius": 0.3,
        "surveillance": [Surveillance.watch],
    }
    assert graph.nodes["hall"]["heading"] is None
    assert graph.graph["name"] == "small-office"


def test_two_way_routes_give_an_edge_each_way_with_the_same_attributes():
    graph = build_graph(OFFICE)
    assert sorted(graph.edges) == [
        ("door-a", "hall"),
        ("door-a", "office-1"),
        ("hall", "door-a"),
        ("office-1", "door-a"),
    ]
    assert graph.edges["hall", "door-a"] == graph.edges["door-a", "hall"]


def test_length_defaults_to_the_straight_line_and_time_is_length_over_speed():
    graph = build_graph(OFFICE)
    straight = graph.edges["hall", "door-a"]
    assert straight == {
        "length": 6.0,
        "speed": 0.5,
        "time": 12.0,
        "procedure": Procedure.straight,
        "surveillance": [Surveillance.watch],
        "route": 0,
    }
    declared = graph.edges["office-1", "door-a"]
    assert declared["length"] == 4.5  # declared, longer than the 4.0 m straight line
    assert declared["time"] == pytest.approx(4.5 / 0.3)
    assert (declared["procedure"], declared["route"]) == (Procedure.clothoid, 1)


def test_oneway_routes_give_one_edge():
    graph = build_graph(WAREHOUSE)
    assert graph.has_edge("aisle-n", "aisle-e")
    assert not graph.has_edge("aisle-e", "aisle-n")
    assert graph.has_edge("bay", "aisle-w") and graph.has_edge("aisle-w", "bay")
    assert graph.number_of_edges() == 4 + 2
    diagonal = graph.edges["aisle-n", "aisle-e"]
    assert diagonal["length"] == pytest.approx(20 * math.sqrt(2))
    assert diagonal["time"] == pytest.approx(20 * math.sqrt(2) / 1.2)


def test_total_route_length_counts_each_route_once():
    assert total_route_length(OFFICE) == pytest.approx(6.0 + 4.5)
    assert total_route_length(WAREHOUSE) == pytest.approx(4 * 20 * math.sqrt(2) + 10 * math.sqrt(2))


def test_strong_connection_follows_route_directions():
    assert is_strongly_connected(build_graph(WAREHOUSE))
    reversed_spur = msgspec.structs.replace(
        WAREHOUSE,
        routes=[*WAREHOUSE.routes[:4], Route(from_="bay", to="aisle-w", oneway=True)],
    )
    assert not is_strongly_connected(build_graph(reversed_spur))
    # the first place, bay, is the reference: none of the aisles leads back to it
    assert unreachable_places(reversed_spur) == ["aisle-n", "aisle-e", "aisle-s", "aisle-w"]


def test_unreachable_places_names_those_cut_off_either_way():
    network = PlaceNetwork(
        name="cut",
        places={name: Place(x=float(i), y=0.0) for i, name in enumerate("abcde")},
        routes=[
            Route(from_="a", to="b"),
            Route(from_="b", to="c", oneway=True),  # c: no way back
            Route(from_="d", to="a", oneway=True),  # d: never reached
        ],
    )
    assert unreachable_places(network) == ["c", "d", "e"]
    assert unreachable_places(WAREHOUSE) == []


def test_a_single_place_is_connected():
    network = load_network(PLACES / "minimal.yaml")
    assert is_strongly_connected(build_graph(network))
    assert unreachable_places(network) == []
    assert total_route_length(network) == 0.0
