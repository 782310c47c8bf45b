"""The JSON Schema of the place-network format, so that an editor's YAML language server
can check and autocomplete building files (docs/files.md §2)."""

from __future__ import annotations

import msgspec

from ronde.places.model import PlaceNetwork

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def place_schema() -> dict:
    """The schema of a place network: the network's object at the root, its parts in $defs."""
    generated = msgspec.json.schema(PlaceNetwork)
    definitions = dict(generated["$defs"])
    root = definitions.pop("PlaceNetwork")
    return {
        "$schema": SCHEMA_DIALECT,
        **root,
        "title": "ronde place network",
        "$defs": definitions,
    }
