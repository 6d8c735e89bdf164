"""The dependency rule of the layout: experiment → library and env; library never imports env or
experiment; env imports nothing of ours; no import cycles; no function-level imports of our own modules.
"""

import ast
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {
    "sb3_slgail": ROOT / "sb3_slgail",
    "phantom_omni": ROOT / "envs" / "phantom_omni",
    "slgail_paper": ROOT / "experiments" / "slgail_paper",
}
ALLOWED = {
    "sb3_slgail": {"sb3_slgail"},
    "phantom_omni": {"phantom_omni"},
    "slgail_paper": {"slgail_paper", "sb3_slgail", "phantom_omni"},
}


def module_name(package: str, path: Path) -> str:
    parts = path.relative_to(PACKAGES[package]).with_suffix("").parts
    return ".".join((package,) + tuple(p for p in parts if p != "__init__"))


def our_imports(path: Path):
    """(imported module, line, at module level?) of every import of our three packages in ``path``."""
    tree = ast.parse(path.read_text())
    top_level = {id(node) for node in tree.body}
    top_level |= {id(n) for node in tree.body if isinstance(node, (ast.If, ast.Try)) for n in ast.walk(node)}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        else:
            continue
        for name in names:
            if name.split(".")[0] in PACKAGES:
                yield name, node.lineno, id(node) in top_level


def all_modules():
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            yield package, path


def test_every_package_imports_only_what_the_rule_allows():
    bad = [f"{path.relative_to(ROOT)}:{line} imports {name}"
           for package, path in all_modules() for name, line, _ in our_imports(path)
           if name.split(".")[0] not in ALLOWED[package]]
    assert not bad, "\n".join(bad)


def test_no_function_level_imports_of_our_modules():
    bad = [f"{path.relative_to(ROOT)}:{line} imports {name} inside a function"
           for _, path in all_modules() for name, line, top in our_imports(path) if not top]
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    known = {module_name(package, path) for package, path in all_modules()}
    graph = defaultdict(set)
    for package, path in all_modules():
        source = module_name(package, path)
        for name, _, _ in our_imports(path):
            target = name if name in known else name.rsplit(".", 1)[0]
            if target in known and target != source and not source.startswith(target + "."):
                graph[source].add(target)
    state: dict = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                cycle = trail[trail.index(nxt):] + [nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for node in sorted(known):
        if node not in state:
            visit(node, [node])


def test_importing_the_algorithms_loads_neither_the_env_nor_the_experiment():
    code = ("import sys, sb3_slgail, sb3_slgail.recurrent_sac, sb3_slgail.slgail; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'phantom_omni', 'slgail_paper'}))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout + result.stderr
