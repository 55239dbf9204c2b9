"""The packages keep their layers: the SDK loads no server side, the planner imports no other
package of twinarm, and the log format needs neither service nor command line."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def loaded_packages(statement: str) -> set[str]:
    """The ``twinarm.*`` packages and third-party top-level modules loaded by ``statement``."""
    code = (
        f"import sys; {statement}; "
        "print(' '.join(sorted({'.'.join(m.split('.')[:2]) if m.startswith('twinarm.') "
        "else m.split('.')[0] for m in sys.modules})))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return set(done.stdout.split())


def twinarm_imports(package: str) -> set[str]:
    """The ``twinarm.<package>`` names imported anywhere in a source package (statically)."""
    found = set()
    for file in (ROOT / package).glob("*.py"):
        for node in ast.walk(ast.parse(file.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            found |= {".".join(n.split(".")[:2]) for n in names if n.startswith("twinarm.")}
    return found


def test_the_sdk_loads_neither_planner_service_log_nor_mcap() -> None:
    loaded = loaded_packages("import twinarm.clients")
    assert "twinarm.clients" in loaded
    server_side = {"twinarm.planner", "twinarm.service", "twinarm.log", "twinarm.evaluation"}
    assert not loaded & (server_side | {"twinarm.cli", "mcap"})


@pytest.mark.parametrize(
    ("package", "allowed"),
    [
        ("planner", set()),
        ("schemas", set()),
        ("clients", {"twinarm.schemas"}),
        ("log", {"twinarm.schemas", "twinarm.planner"}),
        ("service", {"twinarm.planner", "twinarm.schemas", "twinarm.log", "twinarm.clients"}),
    ],
)
def test_a_package_imports_only_the_layers_below_it(package: str, allowed: set[str]) -> None:
    assert twinarm_imports(package) - {f"twinarm.{package}"} <= allowed


def test_importing_the_planner_loads_no_other_twinarm_package() -> None:
    loaded = loaded_packages("import twinarm.planner")
    assert {m for m in loaded if m.startswith("twinarm.")} == {"twinarm.planner"}


def test_the_service_front_loads_no_compiler() -> None:
    """The process holding the Zenoh session imports the service and the planner, not numba:
    the kernels load in the planner processes (see tests/service/test_workers.py)."""
    loaded = loaded_packages("import twinarm.service._server, twinarm.cli.main")
    assert "twinarm.planner" in loaded and not loaded & {"numba", "llvmlite"}


PACKAGES = ("planner", "schemas", "log", "service", "clients", "cli", "evaluation")


def test_every_public_module_says_what_it_exports_and_every_package_is_typed() -> None:
    missing = []
    for package in PACKAGES:
        assert (ROOT / package / "py.typed").is_file(), package
        for file in sorted((ROOT / package).rglob("*.py")):
            name = str(file.relative_to(ROOT))
            if file.name.startswith("_") and file.name != "__init__.py":
                continue
            tree = ast.parse(file.read_text())
            targets = [
                t
                for n in tree.body
                if isinstance(n, ast.Assign | ast.AnnAssign)
                for t in (n.targets if isinstance(n, ast.Assign) else [n.target])
            ]
            if not any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets):
                missing.append(name)
    assert missing == []


PUBLIC_MODULES = {
    "planner": {"method", "urdf"},
    "planner/kernels": set(),
    "schemas": {"codes", "generate", "messages"},
    "log": {"reader", "recorder"},
    "service": {"config", "handler"},
    "clients": set(),
    "cli": {"main", "replay_testing"},
    "evaluation": {
        "baseline",
        "checker",
        "ompl_rrt",
        "plots",
        "render",
        "report",
        "runner",
        "scenarios",
        "suite",
        "toppra_ratio",
    },
}
"""Each package's public modules besides its ``__init__``: every other module is internal and
says so by its underscore name (the msgspec way), its public names re-exported by these."""


@pytest.mark.parametrize("package", sorted(PUBLIC_MODULES))
def test_a_module_is_internal_unless_it_is_one_of_its_packages_public_ones(package: str) -> None:
    public = {file.stem for file in (ROOT / package).glob("*.py") if not file.name.startswith("_")}
    assert public == PUBLIC_MODULES[package]


def test_the_examples_and_the_guides_use_public_modules_only() -> None:
    internal = re.compile(r"twinarm\.[\w.]*\._(?!_)\w+")
    texts = [*sorted((ROOT / "examples").glob("*.py")), ROOT / "README.md"]
    texts += [ROOT / "docs" / name for name in ("contract.md", "urdf.md", "security.md")]
    found = {str(text.relative_to(ROOT)): internal.findall(text.read_text()) for text in texts}
    assert {name: hits for name, hits in found.items() if hits} == {}
