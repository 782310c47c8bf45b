"""Access control of a secure run (`ronde run --secure`): each role's zenoh configuration,
as JSON5 text, from the roles' passwords and the run's endpoints (no files, no randomness).

Every process proves its role to the one it links to by zenoh's user/password
authentication (`transport.auth.usrpwd`); over `tls/` endpoints with certificates given,
mutual TLS as well. The run's hub checks every role against the dictionary of all of
them and filters what each may send and be sent by zenoh's `access_control` rules
(default: deny). The sim's own endpoint (and any a member listens on) knows only the run's
members, so the operator and the viewer can link to the hub alone, as zenoh clients; the
run's nodes link to explicit endpoints with gossip off, so that no node links to a process
it did not choose. What the roles may do, at the hub:

- the sim publishes `sim/**` and `vehicle/**` and answers `vehicle/cmd`, `sim/lockstep` and
  `sim/control`;
- perception and the supervisor publish their own node's keys and their own `sim/ack`;
  perception answers `perception/free` and `perception/near`, which the supervisor asks;
- only the supervisor and the operator query `vehicle/cmd` and `supervisor/mission`, and
  only the operator `sim/control` (`ronde view` with its config pauses the clock);
- the viewer subscribes, per node prefix (`ronde/*/sim/**`, ...: a subscriber on `ronde/**`
  is refused, since no rule names it), and queries `run/description`, nothing else (the
  run's own Foxglove node, RUN_VIEWER, is a viewer whose session waits for the hub).

A refused query is not answered: the asker hears no reply, at once.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ronde import wire

NODE_ROLES = ("sim", "perception", "supervisor")  # a run's processes besides the run itself
CLIENT_ROLES = ("operator", "viewer")  # people's tools: `ronde watch`, `send`, `mission`
ROLES = NODE_ROLES + CLIENT_ROLES
RUN_VIEWER = "foxglove"  # the run's own viewer node: a viewer that waits for the hub

READ = [f"{wire.ROOT}/*/{node}/**" for node in wire.NODES]  # what anyone may hear
DESCRIPTION = f"{wire.ROOT}/*/run/description"
COMMANDS = [f"{wire.ROOT}/*/vehicle/cmd", f"{wire.ROOT}/*/supervisor/mission"]
LOCKSTEP = f"{wire.ROOT}/*/sim/lockstep"
PERCEIVED = [f"{wire.ROOT}/*/perception/free", f"{wire.ROOT}/*/perception/near"]


@dataclass(frozen=True)
class Tls:
    """Mutual TLS: the certificate authority every certificate is checked against, and the
    certificate and key every process of the run presents."""

    ca: Path
    cert: Path
    key: Path


@dataclass(frozen=True)
class Network:
    """What the roles' configurations are made of: the hub's and the sim's endpoints, each
    role's password, the dictionaries the hub and the sim check them against, and TLS."""

    hub: str
    sim: str
    passwords: Mapping[str, str]
    hub_dictionary: Path
    sim_dictionary: Path
    tls: Tls | None = None


@dataclass(frozen=True)
class Rule:
    """Messages of some kinds on some keys, allowed from the role (ingress) or to it
    (egress) at the hub."""

    flow: str
    messages: tuple[str, ...]
    keys: tuple[str, ...]


def _publishes(*keys: str) -> Rule:
    return Rule("ingress", ("put",), keys)


def _hears(*keys: str) -> list[Rule]:
    return [Rule("ingress", ("declare_subscriber",), keys), Rule("egress", ("put",), keys)]


def _answers(*keys: str) -> list[Rule]:
    return [
        Rule("ingress", ("declare_queryable", "reply"), keys),
        Rule("egress", ("query",), keys),
    ]


def _asks(*keys: str) -> list[Rule]:
    return [Rule("ingress", ("query",), keys), Rule("egress", ("reply",), keys)]


# a node learns from the hub who subscribes and who answers, so that it sends them its own
LEARNS = Rule("egress", ("declare_subscriber", "declare_queryable"), (f"{wire.ROOT}/**",))
NODE_HEARS = _hears(f"{wire.ROOT}/**")

PERMISSIONS: dict[str, list[Rule]] = {
    "sim": [
        _publishes(f"{wire.ROOT}/*/sim/**", f"{wire.ROOT}/*/vehicle/**"),
        *_answers(f"{wire.ROOT}/*/vehicle/cmd", LOCKSTEP, wire.CONTROLS),
        *_asks(wire.RUN_PEERS),
        *NODE_HEARS,
        LEARNS,
    ],
    "perception": [
        _publishes(f"{wire.ROOT}/*/perception/**", f"{wire.ROOT}/*/sim/ack/perception"),
        *_answers(*PERCEIVED),
        *_asks(LOCKSTEP),
        *NODE_HEARS,
        LEARNS,
    ],
    "supervisor": [
        _publishes(f"{wire.ROOT}/*/supervisor/**", f"{wire.ROOT}/*/sim/ack/supervisor"),
        *_answers(f"{wire.ROOT}/*/supervisor/mission"),
        *_asks(LOCKSTEP, *PERCEIVED, *COMMANDS),
        *NODE_HEARS,
        LEARNS,
    ],
    "operator": [*_hears(*READ), *_asks(DESCRIPTION, wire.CONTROLS, *COMMANDS)],
    "viewer": [*_hears(*READ), *_asks(DESCRIPTION)],
}


def queries(role: str) -> list[str]:
    """The key expressions `role` may query."""
    return [
        key
        for rule in PERMISSIONS[role]
        if rule.flow == "ingress"
        for key in rule.keys
        if "query" in rule.messages
    ]


def access_control() -> dict[str, Any]:
    """The hub's `access_control` section: each role's permissions as its rules, one
    subject per role (its username), everything else denied."""
    rules, policies = [], []
    for role, permissions in PERMISSIONS.items():
        ids = []
        for index, rule in enumerate(permissions):
            ids.append(f"{role}-{index}")
            rules.append(
                {
                    "id": ids[-1],
                    "permission": "allow",
                    "flows": [rule.flow],
                    "messages": list(rule.messages),
                    "key_exprs": list(rule.keys),
                }
            )
        policies.append({"rules": ids, "subjects": [role]})
    subjects = [{"id": role, "usernames": [role]} for role in PERMISSIONS]
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def dictionary(passwords: Mapping[str, str], roles: tuple[str, ...]) -> str:
    """A usrpwd dictionary file's text: `user:password` for each of `roles`."""
    for role in roles:
        if not passwords[role] or any(c in passwords[role] for c in ":\n\r"):
            raise ValueError(f"password of {role}: expected a non-empty word without ':'")
    return "".join(f"{role}:{passwords[role]}\n" for role in roles)


def _tls(tls: Tls, listens: bool) -> dict[str, Any]:
    both = {
        "root_ca_certificate": str(tls.ca),
        "enable_mtls": True,
        "connect_certificate": str(tls.cert),
        "connect_private_key": str(tls.key),
    }
    if listens:
        both |= {"listen_certificate": str(tls.cert), "listen_private_key": str(tls.key)}
    return both


def role_config(role: str, network: Network) -> dict[str, Any]:
    """The zenoh configuration of `role`, of the run itself (`run`, the hub) or of its own
    viewer (RUN_VIEWER: the viewer's, whose session waits for the hub to come up)."""
    if role == RUN_VIEWER:
        viewer = role_config("viewer", network)
        viewer["connect"] |= {"timeout_ms": -1, "exit_on_failure": False}
        return viewer
    usrpwd: dict[str, Any] = {}
    if role != "run":
        usrpwd = {"user": role, "password": network.passwords[role]}
    if role in ("run", *NODE_ROLES):  # an endpoint a member may listen on checks as the sim's
        dictionary = network.hub_dictionary if role == "run" else network.sim_dictionary
        usrpwd["dictionary_file"] = str(dictionary)
    listen = {"run": [network.hub], "sim": [network.sim]}.get(role, [])
    connect = {"run": [], "sim": [network.hub]}.get(role, [network.hub])
    if role in ("perception", "supervisor"):
        connect = [network.sim, network.hub]
    config: dict[str, Any] = {
        "mode": "client" if role in CLIENT_ROLES else "peer",
        "listen": {"endpoints": listen},
        "connect": {"endpoints": connect},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"auth": {"usrpwd": usrpwd}},
    }
    if network.tls is not None:
        config["transport"]["link"] = {"tls": _tls(network.tls, bool(listen))}
    if role == "run":
        config["access_control"] = access_control()
    else:
        config["metadata"] = {"ronde": {"role": role, "queries": queries(role)}}
    return config


def configs(network: Network) -> dict[str, str]:
    """Every role's configuration (and the run's, `run`, and its viewer's, RUN_VIEWER) as
    JSON5 text, and the hub's and the sim's dictionaries (`hub.dict`, `sim.dict`)."""
    texts = {
        role: json.dumps(role_config(role, network), indent=2) + "\n"
        for role in ("run", *ROLES, RUN_VIEWER)
    }
    texts["hub.dict"] = dictionary(network.passwords, ROLES)
    texts["sim.dict"] = dictionary(network.passwords, NODE_ROLES[1:])
    return texts
