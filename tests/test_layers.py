"""ronde's layers: every import points down (or sideways, within a layer), and no module
imports another module's private names."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

PACKAGE = Path(__file__).parent.parent / "ronde"

# From the bottom up: a module may import from its own layer and the layers below it.
LAYERS = [
    {
        "wire",
        "diagnostics",
        "angles",
        "checks",
        "yamlcheck",
        "yamlsyntax",
        "robot",
        "bus",
        "node",
        "calibration",
        "consistency",
        "access",
        "secure",
        "pace",
    },
    {"recording", "recorder", "tap", "watch", "launch", "demo", "delivered", "crosstalk"},
    {"places"},
    {"foxglove"},
    {"vehicle"},
    {"motion"},
    {"missions"},
    {"sim", "perception"},
    {"supervisor"},
    {
        "run",
        "runfile",
        "filing",
        "scoring",
        "picture",
        "drawer",
        "report",
        "scenario",
        "flight",
        "calibrate",
        "driver",
    },
    {"closed_loop"},
    {"rebuild", "replay", "view"},
    {"cli", "__main__", "testing", "pytest_plugin"},
]
LAYER = {part: level for level, parts in enumerate(LAYERS) for part in parts}


def imports() -> Iterator[tuple[str, str, list[str]]]:
    """(module, imported module, names imported) for every import of ronde within ronde."""
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        module = module.removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module == "ronde":  # `from ronde import wire`: the modules named
                    for alias in node.names:
                        yield module, f"ronde.{alias.name}", []
                elif node.module.split(".")[0] == "ronde":
                    yield module, node.module, [alias.name for alias in node.names]
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.split(".")[0] == "ronde":
                        yield module, alias.name, []


def part(module: str) -> str:
    """The top-level part of ronde a module belongs to: `ronde.sim.core` -> `sim`."""
    names = module.split(".")
    return names[1] if len(names) > 1 else ""


def test_every_part_of_ronde_has_a_layer() -> None:
    parts = {part(module) for module, _, _ in imports()} - {""}
    assert parts <= LAYER.keys(), parts - LAYER.keys()


def test_every_import_points_down_or_sideways() -> None:
    upward = [
        f"{module} imports {target}"
        for module, target, _ in imports()
        if part(target) and LAYER[part(target)] > LAYER[part(module)]
    ]
    assert upward == []


def test_no_module_imports_another_modules_private_names() -> None:
    private = [
        f"{module} imports {name} from {target}"
        for module, target, names in imports()
        for name in names
        if name.startswith("_") and target != module
    ]
    assert private == []
