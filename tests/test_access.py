"""A secure run's access control: the roles' configurations as a pure function, and what
real zenoh sessions opened with them may and may not do (in this process: the hub, the sim
and the clients of a run, without the run)."""

from __future__ import annotations

import json
import re
import shutil
import time
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path

import json5
import pytest
import zenoh

from ronde import wire
from ronde.access import (
    COMMANDS,
    ROLES,
    Network,
    Tls,
    access_control,
    configs,
    dictionary,
    queries,
    role_config,
)
from ronde.bus import BusOptions, authenticated, peer_options, resolved
from ronde.cli import CommandError
from ronde.cli.options import tls as tls_options
from ronde.launch import free_port
from ronde.secure import unanswered, write_secure

from helpers import certificates

PASSWORDS = {role: f"{role}-secret" for role in ROLES}
SETTLE = 0.5  # s for declarations to reach the hub and the sim


def _network(tmp_path: Path, tls: Tls | None = None) -> Network:
    return Network(
        "tcp/127.0.0.1:7600",
        "tcp/127.0.0.1:7601",
        PASSWORDS,
        tmp_path / "hub.dict",
        tmp_path / "sim.dict",
        tls,
    )


def _rules(role: str, flow: str, message: str) -> list[str]:
    """The keys the hub's access control lets `role` send or be sent `message` on."""
    control = access_control()
    mine = {r for p in control["policies"] if role in p["subjects"] for r in p["rules"]}
    return [
        key
        for rule in control["rules"]
        if rule["id"] in mine and flow in rule["flows"] and message in rule["messages"]
        for key in rule["key_exprs"]
    ]


def _may(role: str, flow: str, message: str, key: str) -> bool:
    return any(zenoh.KeyExpr(key).intersects(zenoh.KeyExpr(k)) for k in _rules(role, flow, message))


def test_the_configurations_are_a_pure_function_zenoh_accepts(tmp_path: Path) -> None:
    network = _network(tmp_path, Tls(tmp_path / "ca.pem", tmp_path / "c.pem", tmp_path / "k.pem"))
    texts = configs(network)
    assert texts == configs(network)
    assert set(texts) == {"run", *ROLES, "foxglove", "hub.dict", "sim.dict"}
    for role in ("run", *ROLES, "foxglove"):
        tree = json5.loads(texts[role])
        config = zenoh.Config()
        for key, value in tree.items():  # zenoh refuses an unknown or mistyped field
            config.insert_json5(key, json.dumps(value))
        assert tree["scouting"] == {"multicast": {"enabled": False}, "gossip": {"enabled": False}}
        assert tree["transport"]["link"]["tls"]["enable_mtls"] is True


def test_each_role_proves_itself_and_only_the_hub_and_the_sim_check(tmp_path: Path) -> None:
    network = _network(tmp_path)
    for role in ROLES:
        usrpwd = role_config(role, network)["transport"]["auth"]["usrpwd"]
        assert (usrpwd["user"], usrpwd["password"]) == (role, PASSWORDS[role])
        assert ("dictionary_file" in usrpwd) == (role in ("sim", "perception", "supervisor"))
    run = role_config("run", network)
    assert run["transport"]["auth"]["usrpwd"] == {"dictionary_file": str(network.hub_dictionary)}
    assert run["listen"]["endpoints"] == [network.hub] and run["access_control"]["enabled"]
    texts = configs(network)
    assert texts["hub.dict"].splitlines() == [f"{role}:{role}-secret" for role in ROLES]
    # the sim's endpoint knows only the run's members: operator and viewer link to the hub
    assert texts["sim.dict"].splitlines() == [
        "perception:perception-secret",
        "supervisor:supervisor-secret",
    ]
    for role in ("operator", "viewer"):
        config = role_config(role, network)
        assert config["mode"] == "client" and config["connect"]["endpoints"] == [network.hub]
        assert config["listen"]["endpoints"] == []
    assert role_config("supervisor", network)["connect"]["endpoints"] == [network.sim, network.hub]
    # the run's own viewer (its Foxglove node) is the viewer, whose session waits for the hub
    waits = role_config("foxglove", network)
    assert waits.pop("connect") == {
        "endpoints": [network.hub],
        "timeout_ms": -1,
        "exit_on_failure": False,
    }
    assert waits == {k: v for k, v in role_config("viewer", network).items() if k != "connect"}


def test_a_password_a_dictionary_could_not_hold_is_refused() -> None:
    with pytest.raises(ValueError, match="password of viewer"):
        dictionary({**PASSWORDS, "viewer": "a:b"}, ROLES)
    with pytest.raises(ValueError, match="password of sim"):
        dictionary({**PASSWORDS, "sim": ""}, ROLES)


def test_the_rules_say_who_commands_who_publishes_the_sim_and_that_the_viewer_reads() -> None:
    assert access_control()["default_permission"] == "deny"
    for key in ("ronde/r1/vehicle/cmd", "ronde/r1/supervisor/mission"):
        askers = {role for role in ROLES if _may(role, "ingress", "query", key)}
        assert askers == {"supervisor", "operator"}
    free = "ronde/r1/perception/free"  # the look ahead: perception answers the supervisor
    assert {role for role in ROLES if _may(role, "ingress", "query", free)} == {"supervisor"}
    assert {role for role in ROLES if _may(role, "ingress", "reply", free)} == {"perception"}
    for key in ("ronde/r1/sim/clock", "ronde/r1/sim/doors", "ronde/r1/sim/batch/perception"):
        assert {role for role in ROLES if _may(role, "ingress", "put", key)} == {"sim"}
    for member in ("perception", "supervisor"):  # a member acknowledges the sim's ticks
        ack = f"ronde/r1/sim/ack/{member}"
        assert {role for role in ROLES if _may(role, "ingress", "put", ack)} == {"sim", member}
    for message in ("put", "declare_queryable", "reply"):
        assert _rules("viewer", "ingress", message) == []
    assert _rules("viewer", "ingress", "query") == ["ronde/*/run/description"]
    assert queries("viewer") == ["ronde/*/run/description"]
    assert set(queries("operator")) == {"ronde/*/run/description", wire.CONTROLS, *COMMANDS}
    control = "ronde/r1/sim/control"  # the clock's pause and speed: the operator's alone
    assert {role for role in ROLES if _may(role, "ingress", "query", control)} == {"operator"}
    assert {role for role in ROLES if _may(role, "ingress", "reply", control)} == {"sim"}
    subscribed = _rules("viewer", "ingress", "declare_subscriber")
    assert subscribed == [f"ronde/*/{node}/**" for node in wire.NODES]  # per node, not **


def test_the_run_writes_its_files_for_its_owner_alone(tmp_path: Path) -> None:
    files = write_secure(tmp_path / "secure", "tcp/127.0.0.1:7600", "tcp/127.0.0.1:7601")
    assert set(files) == {"run", *ROLES, "foxglove"}
    assert (tmp_path / "secure").stat().st_mode & 0o777 == 0o700
    for path in (tmp_path / "secure").iterdir():
        assert path.stat().st_mode & 0o777 == 0o600
    again = write_secure(tmp_path / "again", "tcp/127.0.0.1:7600", "tcp/127.0.0.1:7601")
    first = json5.loads(files["viewer"].read_text())["transport"]["auth"]["usrpwd"]
    second = json5.loads(again["viewer"].read_text())["transport"]["auth"]["usrpwd"]
    assert first["password"] != second["password"] and len(first["password"]) >= 32


def test_a_role_s_config_file_gives_its_endpoints_and_asks_for_per_node_subscribers(
    tmp_path: Path,
) -> None:
    files = write_secure(tmp_path / "secure", "tcp/127.0.0.1:7600", "tcp/127.0.0.1:7601")
    options = peer_options(config_file=files["viewer"], eager=True)
    assert resolved(options).connect == ("tcp/127.0.0.1:7600",)
    assert resolved(options).listen == ()
    given = peer_options(connect=("tcp/127.0.0.1:7999",), config_file=files["viewer"])
    assert resolved(given).connect == ("tcp/127.0.0.1:7999",)  # what the user names wins
    assert authenticated(options) and not authenticated(peer_options())
    assert not authenticated(BusOptions(config_file=files["run"]))  # it checks, proves nothing
    refused = unanswered("ronde/r1/vehicle/cmd", files["viewer"])
    assert "refused" in refused and "viewer" in refused and "ronde/*/run/description" in refused
    assert unanswered("ronde/r1/vehicle/cmd", files["operator"]) == ""
    assert unanswered("ronde/r1/vehicle/cmd", None) == ""


def test_mutual_tls_needs_its_three_files_secure_and_a_tls_endpoint(tmp_path: Path) -> None:
    ca, cert, key = (tmp_path / name for name in ("ca.pem", "cert.pem", "key.pem"))
    for path in (ca, cert, key):
        path.write_text("-----BEGIN CERTIFICATE-----\n")
    none, mission = tmp_path / "none.pem", tmp_path / "night.mission"
    mission.write_text("be at dock during +1s-+2s\n")
    hub = "tls/127.0.0.1:7447"
    assert tls_options(True, hub, None, None, None) is None
    assert tls_options(True, hub, ca, cert, key) == Tls(ca, cert, key)
    refusals = {
        "--tls-key: mutual TLS needs all of": (True, hub, ca, cert, None),
        "they go with --secure": (False, hub, ca, cert, key),
        "needs a tls/ endpoint: tls/127.0.0.1:7447": (True, "tcp/127.0.0.1:7447", ca, cert, key),
        f"--tls-ca: cannot read {none}": (True, hub, none, cert, key),
        f"--tls-key: {mission}: expected a PEM file": (True, hub, ca, cert, mission),
    }
    for message, given in refusals.items():
        with pytest.raises(CommandError, match=re.escape(message)):
            tls_options(*given)


def test_the_keys_are_split_per_node_where_a_scope_spans_several() -> None:
    nodes = wire.NODES
    assert wire.by_node("ronde/**") == [f"ronde/*/{node}/**" for node in nodes]
    assert wire.by_node("ronde/r1/**") == [f"ronde/r1/{node}/**" for node in nodes]
    assert wire.by_node("ronde/r1/*/events/**") == [f"ronde/r1/{n}/events/**" for n in nodes]
    assert wire.by_node("ronde/r1/sim/clock") == ["ronde/r1/sim/clock"]
    assert wire.by_node("other/**") == ["other/**"]


def _open(text: str, **overrides: object) -> zenoh.Session:
    tree = json5.loads(text)
    config = zenoh.Config()
    for key, value in {**tree, **overrides}.items():
        config.insert_json5(key, json.dumps(value))
    return zenoh.open(config)


@pytest.fixture
def secured(tmp_path: Path) -> Iterator[tuple[dict[str, str], list[str], zenoh.Publisher]]:
    """A run's hub and sim opened with their generated configurations, the sim answering
    `vehicle/cmd` and hearing its robot's keys; the texts, the keys the sim heard and its
    clock's publisher."""
    hub, sim = (f"tcp/127.0.0.1:{free_port()}" for _ in range(2))
    texts = configs(Network(hub, sim, PASSWORDS, tmp_path / "hub.dict", tmp_path / "sim.dict"))
    for name in ("hub.dict", "sim.dict"):
        (tmp_path / name).write_text(texts[name])
    heard: list[str] = []
    with ExitStack() as stack:
        run = stack.enter_context(_open(texts["run"]))
        run.declare_queryable("ronde/r1/run/description", lambda q: q.reply(q.key_expr, b"{}"))
        node = stack.enter_context(_open(texts["sim"]))
        node.declare_queryable("ronde/r1/vehicle/cmd", lambda q: q.reply(q.key_expr, b"ok"))
        node.declare_subscriber("ronde/r1/**", lambda s: heard.append(str(s.key_expr)))
        clock = node.declare_publisher("ronde/r1/sim/clock")
        deadline = time.monotonic() + 10.0
        while not list(run.info.peers_zid()):
            assert time.monotonic() < deadline, "the sim did not link to the hub"
            time.sleep(0.05)
        stack.callback(clock.undeclare)
        yield texts, heard, clock


def _asked(session: zenoh.Session, key: str) -> list[bytes]:
    return [r.ok.payload.to_bytes() for r in session.get(key, timeout=2.0) if r.ok is not None]


def test_real_sessions_the_viewer_reads_the_operator_commands(secured: tuple) -> None:
    texts, heard, clock = secured
    with ExitStack() as stack:
        viewer, everywhere, operator = (
            stack.enter_context(_open(texts[role])) for role in ("viewer", "viewer", "operator")
        )
        per_node, everything = [], []
        viewer.declare_subscriber("ronde/*/sim/**", lambda s: per_node.append(s))
        everywhere.declare_subscriber("ronde/**", lambda s: everything.append(s))
        deadline = time.monotonic() + 5.0
        while not per_node and time.monotonic() < deadline:
            clock.put(b"{}")
            time.sleep(0.05)
        assert per_node, "the viewer's per-node subscriber heard the sim"
        assert everything == []  # a subscriber on ronde/** is refused: no rule names it
        started = time.monotonic()
        assert _asked(viewer, "ronde/r1/vehicle/cmd") == []  # refused: no reply, at once
        assert time.monotonic() - started < 1.0
        assert _asked(viewer, "ronde/r1/run/description") == [b"{}"]
        assert _asked(operator, "ronde/r1/vehicle/cmd") == [b"ok"]
        viewer.put("ronde/r1/sim/doors", b'{"door": "d1", "open": true}')
        operator.put("ronde/r1/sim/doors", b'{"door": "d1", "open": true}')
        time.sleep(SETTLE)
    assert "ronde/r1/sim/doors" not in heard  # only the sim publishes sim/*


def test_real_sessions_without_or_with_wrong_credentials_get_none(secured: tuple) -> None:
    texts, _, _ = secured
    viewer = json5.loads(texts["viewer"])
    hub = viewer["connect"]["endpoints"][0]
    sim = json5.loads(texts["sim"])["listen"]["endpoints"][0]
    wrong = {"user": "viewer", "password": "guessed"}
    for overrides in (
        {"transport/auth/usrpwd": {}},
        {"transport/auth/usrpwd": wrong},
        {"transport/auth/usrpwd": {"user": "sim", "password": "guessed"}},
        {"connect/endpoints": [sim]},  # the sim's endpoint knows the run's members alone
    ):
        with pytest.raises(zenoh.ZError, match="Unable to connect"):
            _open(texts["viewer"], **overrides)
    assert hub != sim


@pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl makes the certificates")
def test_real_sessions_over_mutual_tls_refuse_a_client_without_a_certificate(
    tmp_path: Path,
) -> None:
    tls = Tls(*certificates(tmp_path))
    hub, sim = f"tls/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    network = Network(hub, sim, PASSWORDS, tmp_path / "hub.dict", tmp_path / "sim.dict", tls)
    texts = configs(network)
    for name in ("hub.dict", "sim.dict"):
        (tmp_path / name).write_text(texts[name])
    with _open(texts["run"]), _open(texts["sim"]) as node:
        node.declare_queryable("ronde/r1/vehicle/cmd", lambda q: q.reply(q.key_expr, b"ok"))
        with _open(texts["supervisor"]) as member:  # a member links to the sim and the hub
            deadline = time.monotonic() + 5.0
            while len(list(member.info.peers_zid())) < 2:
                assert time.monotonic() < deadline, "the supervisor did not link to both"
                time.sleep(0.05)
        with _open(texts["operator"]) as operator:
            deadline = time.monotonic() + 5.0
            while not (answers := _asked(operator, "ronde/r1/vehicle/cmd")):
                assert time.monotonic() < deadline, "the operator got no answer over TLS"
            assert answers == [b"ok"]
        authority_only = {"transport/link/tls": {"root_ca_certificate": str(tls.ca)}}
        for overrides in (authority_only, {"connect/endpoints": [hub.replace("tls/", "tcp/")]}):
            with pytest.raises(zenoh.ZError, match="Unable to connect"):
                _open(texts["operator"], **overrides)
