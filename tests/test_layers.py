"""The import layers of terra: one direction, no circles (imports inside functions included).

Every module's imports of terra are read from its source (``ast``), at top level and inside
functions, and checked against :data:`LAYERS`, lowest first: a module imports only from its
own layer or a lower one, and the import graph has no circle. ``batch`` stands beside the
physics: it imports nothing of terra but the foundations. The README's Layout section
gives the same order.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "terra"

#: (layer, module patterns), lowest first. ``*`` matches one or more name parts.
LAYERS = (
    ("foundations", ("terra.files", "terra.table_files", "terra.parquet_files",
                     "terra.resources", "terra.units", "terra.cluster", "terra.data")),
    ("equations", ("terra.equations", "terra.equations.*")),
    ("model", ("terra.model", "terra")),
    ("io", ("terra.io", "terra.io.*")),
    ("beside the paper", ("terra.fig20", "terra.crosscheck", "terra.uncertainty", "terra.mobility",
                          "terra.mobility_spread", "terra.machine", "terra.machine_spread",
                          "terra.selection", "terra.site")),
    ("output", ("terra.output", "terra.partitioned", "terra.sweep")),
    ("analysis", ("terra.analysis", "terra.analysis.*")),
    ("report content", ("terra.reports", "terra.reports.*")),
    ("batch", ("terra.batch", "terra.batch.*")),
    ("report build", ("terra.reports.build",)),
    ("cli", ("terra.cli", "terra.serve")),
)
#: What ``batch`` may import of terra besides itself: it knows no physics.
BATCH_MAY_IMPORT = ("foundations",)


def _module_name(path):
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules():
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


MODULES = _modules()


def layer_of(module):
    """Index in :data:`LAYERS` of the most specific pattern matching ``module``."""
    best = None
    for i, (_, patterns) in enumerate(LAYERS):
        for pattern in patterns:
            regex = re.escape(pattern).replace(r"\*", r"[\w.]+") + "$"
            if re.match(regex, module):
                score = len(pattern.replace("*", ""))
                if best is None or score > best[0]:
                    best = (score, i)
    return None if best is None else best[1]


def imports(module, source=None):
    """[(imported terra module, line, inside a function)] of ``module``'s source."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8") if source is None else source)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    inside = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
              for n in ast.walk(f) if n is not f}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            # `from pkg import mod` imports the module pkg.mod; `from mod import name`, mod
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                       for a in node.names]
        else:
            continue
        for target in dict.fromkeys(targets):
            if target.split(".")[0] != "terra":
                continue
            while target not in MODULES and "." in target:
                target = target.rpartition(".")[0]
            if target != module:
                found.append((target, node.lineno, id(node) in inside))
    return found


GRAPH = {m: imports(m) for m in MODULES}


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer_of(m) is None] == []


def upward(graph):
    """Each import of ``graph`` ({module: imports}) into a higher layer, or out of batch."""
    wrong = []
    for module, found in graph.items():
        mine = layer_of(module)
        for target, line, _ in found:
            theirs = layer_of(target)
            batch = LAYERS[mine][0] == "batch" and LAYERS[theirs][0] not in (
                "batch", *BATCH_MAY_IMPORT)
            if theirs > mine or batch:
                wrong.append(f"{module}:{line} ({LAYERS[mine][0]}) imports {target} "
                             f"({LAYERS[theirs][0]})")
    return wrong


def circles(graph):
    """Each circle of ``graph``'s imports, as "a → b → a"."""
    edges = {m: sorted({t for t, _, _ in found}) for m, found in graph.items()}
    found, state = [], {}

    def visit(m, stack):
        state[m] = "open"
        stack.append(m)
        for t in edges.get(m, ()):
            if state.get(t) == "open":
                found.append(" → ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t, stack)
        stack.pop()
        state[m] = "done"

    for m in edges:
        if m not in state:
            visit(m, [])
    return found


def test_imports_go_down_the_layers():
    assert upward(GRAPH) == []


def test_batch_imports_nothing_of_terra_but_the_foundations():
    batch = [m for m in MODULES if LAYERS[layer_of(m)][0] == "batch"]
    assert len(batch) >= 8
    used = {t for m in batch for t, _, _ in GRAPH[m]}
    assert {LAYERS[layer_of(t)][0] for t in used} <= {"batch", *BATCH_MAY_IMPORT}, used


def test_no_circles():
    assert circles(GRAPH) == []


def reason_for(lines, line):
    """The text of an import at ``line`` (1-based) and of the comments and imports just above
    it: where a group of lazy imports says why."""
    block, i = [], line - 1
    while i >= 0:
        text = lines[i].strip()
        if i < line - 1 and not (text.startswith(("#", "from ", "import ", "try:")) or not text):
            break
        block.append(text)
        i -= 1
    return " ".join(block)


def test_imports_inside_functions_say_why():
    """A terra import inside a function keeps a heavy or optional dependency off a path:
    the line, or a comment just above its group of imports, says so with the word "lazy"."""
    silent = []
    for module, found in GRAPH.items():
        lines = MODULES[module].read_text(encoding="utf-8").splitlines()
        for target, line, inner in found:
            if inner and "lazy" not in reason_for(lines, line).lower():
                silent.append(f"{module}:{line} imports {target}")
    assert silent == []


def test_a_lazy_reason_covers_its_group_of_imports_only():
    lines = ["def f():", "    # lazy: pandas off --help", "    from . import a",
             "    from .b import c", "    x = 1", "    from .d import e"]
    assert "lazy" in reason_for(lines, 4)
    assert "lazy" not in reason_for(lines, 6)


@pytest.mark.parametrize("module,expected", [
    ("terra.files", "foundations"), ("terra.equations._compiled", "equations"),
    ("terra", "model"), ("terra.io.cases", "io"), ("terra.reports.build", "report build"),
    ("terra.reports.plots", "report content"), ("terra.batch", "batch")])
def test_layer_of(module, expected):
    assert LAYERS[layer_of(module)][0] == expected


def test_the_checks_see_an_upward_import_and_a_circle_hidden_in_a_function():
    source = ("from ..output import output_frame\n"
              "from . import paper\n"
              "def f():\n    from terra.uncertainty import propagate\n")
    found = imports("terra.io.cases", source)
    assert found == [("terra.output", 1, False), ("terra.io.paper", 2, False),
                     ("terra.uncertainty", 4, True)]
    graph = {"terra.io.cases": found,
             "terra.uncertainty": [("terra.io.cases", 9, False)]}
    assert len(upward(graph)) == 2 and "imports terra.output (output)" in upward(graph)[0]
    assert circles(graph) == ["terra.io.cases → terra.uncertainty → terra.io.cases"]
    assert upward({"terra.batch.index": [("terra.model", 3, True)]}) != []
