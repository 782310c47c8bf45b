"""A secure run's files, and what a client makes of them.

`write_secure` draws a random password for every role of one run and writes the
dictionaries and every role's zenoh configuration (ronde.access) into the run's
`secure/` folder, readable by its owner alone: `operator.json5` and `viewer.json5` are
what `ronde send`, `mission`, `watch` and `record` take as `--zenoh-config`.
`unanswered` says why a query under such a configuration got no answer: the access
control refuses that role the query, or none answered.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

import json5
import zenoh

from ronde.access import ROLES, Network, Tls, configs

PASSWORD_BYTES = 24  # of randomness in each role's password


def write_secure(folder: Path, hub: str, sim: str, tls: Tls | None = None) -> dict[str, Path]:
    """Write this run's credentials and configurations into `folder`; each role's
    configuration file (and the run's own, `run`)."""
    folder.mkdir(parents=True, exist_ok=True)
    folder.chmod(0o700)
    folder = folder.resolve()
    passwords = {role: secrets.token_urlsafe(PASSWORD_BYTES) for role in ROLES}
    network = Network(hub, sim, passwords, folder / "hub.dict", folder / "sim.dict", tls)
    written = {}
    for name, text in configs(network).items():
        path = folder / (name if name.endswith(".dict") else f"{name}.json5")
        descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(descriptor, "w", encoding="utf-8") as out:
            out.write(text)
        written[name] = path
    return {name: path for name, path in written.items() if not name.endswith(".dict")}


def unanswered(key: str, config_file: Path | None) -> str:
    """Why a query on `key` may have got no answer, under the configuration of
    `config_file`: its role may not ask that (a secure run's configuration says which
    queries its role may make), or nothing answered."""
    role, allowed = _role(config_file)
    if role is None:
        return ""
    if not any(zenoh.KeyExpr(key).intersects(zenoh.KeyExpr(k)) for k in allowed):
        return (
            f": refused, the network's access control lets the {role} (--zenoh-config "
            f"{config_file}) query only {', '.join(allowed) or 'nothing'}"
        )
    return ""


def _role(config_file: Path | None) -> tuple[str | None, list[str]]:
    """The role a secure run's configuration file is for, and what it may query."""
    if config_file is None:
        return None, []
    try:
        tree = json5.loads(config_file.read_text(encoding="utf-8"))
        found = tree["metadata"]["ronde"]
        return str(found["role"]), [str(key) for key in found["queries"]]
    except (OSError, ValueError, KeyError, TypeError):
        return None, []
