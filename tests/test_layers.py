"""Imports run one way, upward (style rule 12).

::

    cli, evaluation            the pantomime command and the offline tools: anything below
    service                    the running service: recogniser, contract, tracker
    tracker, sim               sources of joints, the vehicle: recogniser, contract
    contract                   the wire and disk contract: recogniser
    recogniser                 the numeric core: nothing of ours

Checked on the source (every import statement, including those inside functions), so a
lazy import cannot hide a dependency.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
FIRST_PARTY = {"recogniser", "contract", "tracker", "sim", "service", "evaluation", "cli"}
ALLOWED: dict[str, set[str]] = {
    "recogniser": set(),
    "contract": {"recogniser"},
    "tracker": {"recogniser", "contract"},
    "sim": {"recogniser", "contract"},
    "service": {"recogniser", "contract", "tracker"},
    "evaluation": {"recogniser", "contract", "tracker", "sim", "service"},
    "cli": {"recogniser", "contract", "tracker", "sim", "service", "evaluation"},
}


def first_party_imports(path: Path) -> set[str]:
    """The first-party top-level packages a source file imports (absolute imports only)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names & FIRST_PARTY


def test_every_package_has_a_layer():
    packages = {p.parent.name for p in REPO.glob("*/__init__.py")} - {"tests", "bench"}
    assert packages == set(ALLOWED)


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_imports_run_one_way(package):
    sources = sorted((REPO / package).rglob("*.py"))
    assert sources
    wrong = {
        str(source.relative_to(REPO)): sorted(imported)
        for source in sources
        if (imported := first_party_imports(source) - ALLOWED[package] - {package})
    }
    assert not wrong, f"{package} may import only {sorted(ALLOWED[package])}: {wrong}"


def test_the_check_sees_a_lazy_import_against_the_direction(tmp_path):
    source = tmp_path / "bad.py"
    source.write_text("import numpy\n\ndef f():\n    from service.hub import StreamHub\n")
    assert first_party_imports(source) == {"service"}
