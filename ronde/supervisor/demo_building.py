"""The demo building kept parsed beside its YAML (`lab.parsed.json`): the place network that
`load_building` reads from `lab.yaml`, with the SHA-256 of the text it was read from.

Reading and checking `lab.yaml` (two passes of ruamel's pure-Python parser, then the
building's and the supervisor's checks) cost every command that flies the demo some 0.07 s
of its start; decoding the parsed form costs a millisecond. It is used only while the YAML's
text is the one it was made from: an edited `lab.yaml` is read and checked as any building
is (and its errors told with their lines), until the parsed form is written again with
`python -m ronde.supervisor.demo_building`.
"""

from __future__ import annotations

import hashlib

import msgspec

from ronde.demo import DEMO_BUILDING
from ronde.places.model import PlaceNetwork

DEMO_PARSED = DEMO_BUILDING.with_name("lab.parsed.json")


class Parsed(msgspec.Struct, frozen=True):
    """A building's place network and the SHA-256 (hex) of the YAML text it was read from."""

    sha256: str
    network: PlaceNetwork


def digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def parsed_demo(text: str) -> PlaceNetwork | None:
    """The demo building's network, if its parsed form was made from `text`; else None."""
    try:
        parsed = msgspec.json.decode(DEMO_PARSED.read_bytes(), type=Parsed)
    except (OSError, msgspec.DecodeError):
        return None
    return parsed.network if parsed.sha256 == digest(text) else None


def write_parsed() -> None:
    """Read and check `lab.yaml` as any building is read, and keep what was read."""
    from ronde.diagnostics import read_input
    from ronde.places.load import parse_network
    from ronde.supervisor.drivable import driving_faults
    from ronde.yamlcheck import MAX_BYTES

    text = read_input(DEMO_BUILDING, MAX_BYTES)
    network = parse_network(text, str(DEMO_BUILDING), checks=(driving_faults,))
    data = msgspec.json.format(msgspec.json.encode(Parsed(digest(text), network)), indent=1)
    DEMO_PARSED.write_bytes(data + b"\n")


if __name__ == "__main__":
    write_parsed()
