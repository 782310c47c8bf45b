"""`ronde check`, `ronde schema` and `ronde show`, run as a user runs them."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from ronde.places.schema import place_schema

from helpers import DATA, run_ronde

pytestmark = pytest.mark.processes

PLACES = DATA / "places"


def summary(stdout: str) -> dict[str, str]:
    """The `name value` rows that `ronde check` prints."""
    rows = [re.split(r"\s{2,}", line.strip()) for line in stdout.splitlines()[1:]]
    return dict(rows)


def test_check_summarises_a_valid_network():
    result = run_ronde("check", PLACES / "office.yaml")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert f"ok: {PLACES / 'office.yaml'} is a valid place network" in result.stdout
    assert summary(result.stdout) == {
        "name": "small-office",
        "frame": "office",
        "places": "3",
        "routes": "2",
        "regions": "1",
        "walls": "2",
        "doors": "1",
        "beacons": "1",
        "route length": "10.50 m",
        "strongly connected": "yes",
    }


def test_check_defaults_to_the_bundled_demo_building():
    result = run_ronde("check")
    assert result.returncode == 0, result.stderr
    assert "lab.yaml is a valid place network" in result.stdout
    assert summary(result.stdout)["name"] == "lifia-lab"


BAD = {
    "many-errors.yaml": "many-errors.yaml:3:30: places.hall.radius: must be positive, got -1",
    "duplicate.yaml": "duplicate.yaml:4:3: places.hall: duplicate key 'hall'",
    "cut-off.yaml": "cut-off.yaml:5:3: places.attic: place 'attic' cannot be reached from 'hall'",
    "bomb.yaml": "bomb.yaml:8:49: aliases expand to more than 10000 nodes",
    "not-a-mapping.yaml": "not-a-mapping.yaml:1:1: expected a mapping with name and places",
    "empty.yaml": "empty.yaml:1:1: empty file",
}


@pytest.mark.parametrize(("name", "expected"), BAD.items(), ids=BAD.keys())
def test_check_refuses_a_bad_network_naming_file_and_line(name: str, expected: str):
    result = run_ronde("check", PLACES / name)
    assert result.returncode == 2
    assert f"error: {PLACES / expected}" in result.stderr
    assert "Traceback" not in result.stderr
    assert result.stdout == ""


def test_check_reports_every_error_of_a_file():
    result = run_ronde("check", PLACES / "many-errors.yaml")
    lines = result.stderr.splitlines()
    assert len(lines) == 10
    assert all(line.startswith(f"error: {PLACES / 'many-errors.yaml'}:") for line in lines)


def test_check_refuses_a_missing_file():
    result = run_ronde("check", PLACES / "nowhere.yaml")
    assert result.returncode == 2
    assert result.stderr == f"error: {PLACES / 'nowhere.yaml'}: no such file\n"


def test_check_refuses_a_file_that_is_not_text(tmp_path: Path):
    path = tmp_path / "photo.yaml"
    path.write_bytes(b"name: t\nplaces: \xff\xd8\xff\xe0")
    result = run_ronde("check", path)
    assert result.returncode == 2
    assert result.stderr == f"error: {path}:2:9: not UTF-8 text: byte 0xff at byte offset 16\n"


def test_schema_prints_the_json_schema():
    result = run_ronde("schema")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == place_schema()


def test_schema_names_fields_as_the_user_writes_them():
    schema = place_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["title"] == "ronde place network"
    assert schema["required"] == ["name", "places"]
    route = schema["$defs"]["Route"]
    assert "from" in route["properties"] and "from_" not in route["properties"]
    assert route["required"] == ["from", "to"]
    assert schema["$defs"]["Procedure"]["enum"] == ["clothoid", "follow-wall", "straight"]
    text = json.dumps(schema)
    references = {part.split('"')[0] for part in text.split('"$ref": "#/$defs/')[1:]}
    assert references == {"Place", "Route", "Procedure", "Surveillance", "Door", "Beacon"}
    assert references <= set(schema["$defs"])


def test_show_draws_the_map(tmp_path: Path):
    out = tmp_path / "maps" / "warehouse.png"
    result = run_ronde("show", PLACES / "warehouse.yaml", "--out", out)
    assert result.returncode == 0, result.stderr
    assert result.stdout == f"map of warehouse written to {out}\n"
    assert out.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_show_writes_the_format_its_extension_names(tmp_path: Path):
    for name, start in (("map.svg", b"<?xml"), ("map.PDF", b"%PDF")):
        out = tmp_path / name
        result = run_ronde("show", "--out", out)
        assert result.returncode == 0, result.stderr
        assert out.read_bytes().startswith(start)
    assert b"<svg" in (tmp_path / "map.svg").read_bytes()


def test_show_refuses_an_extension_it_cannot_write(tmp_path: Path):
    for name in ("map.gif", "map"):
        out = tmp_path / name
        result = run_ronde("show", "--out", out)
        assert result.returncode == 2
        assert result.stderr == (
            f"error: --out: cannot write {name!r}: give a file ending in .png, .svg or .pdf\n"
        )
        assert not out.exists()


def test_show_refuses_a_bad_network(tmp_path: Path):
    out = tmp_path / "map.png"
    result = run_ronde("show", PLACES / "duplicate.yaml", "--out", out)
    assert result.returncode == 2
    assert "duplicate.yaml:4:3: places.hall: duplicate key 'hall'" in result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()


def test_help_lists_the_commands():
    result = run_ronde("--help")
    assert result.returncode == 0
    for command in ("check", "schema", "show"):
        assert command in result.stdout
