"""tracker.thesis is numeric: numpy, scipy and scikit-learn, the project's own core, nothing else
(no OpenCV, no zenoh), checked on the source as for the recogniser."""

import ast
import sys
from pathlib import Path

import tracker.thesis

# threadpoolctl: installed by scikit-learn (its dependency), used to train on one thread
ALLOWED = {"numpy", "scipy", "sklearn", "threadpoolctl", "recogniser", "tracker"}
ALLOWED_TRACKER = {"tracker.body", "tracker.importers", "tracker.thesis"}


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def test_the_pose_model_imports_only_the_numeric_stack():
    sources = sorted(Path(tracker.thesis.__file__).parent.glob("*.py"))
    assert len(sources) >= 12
    for source in sources:
        for name in _imports(source):
            top = name.split(".")[0]
            if top in sys.stdlib_module_names:
                continue
            assert top in ALLOWED, f"{source.name} imports {name}"
            if top == "tracker":
                assert any(name.startswith(a) for a in ALLOWED_TRACKER), f"{source.name}: {name}"
