"""The numeric core imports numpy, scipy and scikit-learn only (style rule 1).

Checked on the source (every import statement in ``recogniser/``), not on ``sys.modules``:
scikit-learn itself may load pandas when it is installed, which is not the core's doing.
"""

import ast
from pathlib import Path

import recogniser

ALLOWED = {"numpy", "scipy", "sklearn", "recogniser"}
# The standard library the core needs: data structures and typing, and one clock (the
# evaluation reports fit and predict times). Nothing that reads or writes files, sockets,
# processes or the environment.
STDLIB_ALLOWED = {
    "__future__",
    "abc",
    "collections",
    "dataclasses",
    "enum",
    "functools",
    "itertools",
    "math",
    "numbers",
    "time",
    "typing",
}


def _imported_packages(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_recogniser_imports_only_numpy_scipy_and_scikit_learn():
    sources = sorted(Path(recogniser.__file__).parent.rglob("*.py"))
    assert len(sources) >= 10
    for source in sources:
        foreign = _imported_packages(source) - ALLOWED - STDLIB_ALLOWED
        assert not foreign, f"{source.name} imports {sorted(foreign)}"


def test_the_check_catches_a_foreign_import(tmp_path):
    module = tmp_path / "bad.py"
    module.write_text(
        "import zenoh\nfrom matplotlib import pyplot\nimport numpy as np\n"
        "import os\nfrom pathlib import Path\nimport json, socket\nfrom collections import deque\n"
    )
    assert _imported_packages(module) - ALLOWED - STDLIB_ALLOWED == {
        "zenoh",
        "matplotlib",
        "os",
        "pathlib",
        "json",
        "socket",
    }
