"""Zenoh sessions: defaults, the user's config file, endpoint overrides, a real exchange."""

from __future__ import annotations

import json
import socket
import threading
from pathlib import Path

import pytest

from ronde.bus import BusError, BusOptions, hub_options, open_session, peer_options, zenoh_config


def _get(options: BusOptions, key: str) -> object:
    return json.loads(zenoh_config(options).get_json(key))


def test_defaults_are_peer_mode_without_multicast() -> None:
    options = peer_options()
    assert _get(options, "mode") == "peer"
    assert _get(options, "scouting/multicast/enabled") is False
    assert _get(options, "connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert _get(hub_options(), "listen/endpoints") == ["tcp/127.0.0.1:7447"]


def test_config_file_overrides_defaults_leaf_by_leaf(tmp_path: Path) -> None:
    file = tmp_path / "zenoh.json5"
    file.write_text(
        "{ // a user's file\n scouting: { gossip: { enabled: false } },\n"
        " listen: { endpoints: ['tcp/127.0.0.1:7999'] } }\n"
    )
    options = BusOptions(config_file=file)
    assert _get(options, "scouting/gossip/enabled") is False
    assert _get(options, "scouting/multicast/enabled") is False
    assert _get(options, "listen/endpoints") == ["tcp/127.0.0.1:7999"]


def test_explicit_endpoints_override_the_config_file(tmp_path: Path) -> None:
    file = tmp_path / "zenoh.json5"
    file.write_text("{listen: {endpoints: ['tcp/127.0.0.1:7999']}}")
    options = BusOptions(listen=("tcp/127.0.0.1:7001",), config_file=file)
    assert _get(options, "listen/endpoints") == ["tcp/127.0.0.1:7001"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("{mode: ", "not valid JSON5"),
        ("[1, 2]", "must be a JSON5 object"),
        ("{mode: 'sideways'}", "zenoh config mode"),
    ],
)
def test_bad_config_files_are_refused_by_name(tmp_path: Path, text: str, expected: str) -> None:
    file = tmp_path / "bad.json5"
    file.write_text(text)
    with pytest.raises(BusError, match=expected):
        zenoh_config(BusOptions(config_file=file))


def test_missing_config_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(BusError, match=r"nowhere\.json5"):
        zenoh_config(BusOptions(config_file=tmp_path / "nowhere.json5"))


def test_bad_endpoint_is_a_bus_error() -> None:
    with pytest.raises(BusError), open_session(BusOptions(listen=("carrier-pigeon/x",))):
        pass


def test_an_endpoint_something_else_holds_is_named_with_the_option_that_moves(hub: str) -> None:
    port = int(hub.rsplit(":", 1)[1])
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", port))
        holder.listen()
        with pytest.raises(BusError) as refused, open_session(hub_options((hub,))):
            pass
    assert str(refused.value) == (
        f"cannot listen on {hub}: the address is in use (by another ronde run, sim or "
        "replay?); choose another with --listen ENDPOINT"
    )


def test_two_peers_exchange_on_loopback(hub: str) -> None:
    received = threading.Event()
    with open_session(hub_options((hub,))) as a, open_session(peer_options(connect=(hub,))) as b:
        sub = a.declare_subscriber("ronde/test/**", lambda s: received.set())
        for _ in range(50):
            b.put("ronde/test/ping", b"{}")
            if received.wait(0.1):
                break
        sub.undeclare()
    assert received.is_set()
