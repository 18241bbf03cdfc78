"""Meta-tests: the house rules every public function and class follows."""

from __future__ import annotations

import enum
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import eye_vision
import qcontrol


def public_objects():
    for package in (qcontrol, eye_vision):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if info.name.rsplit(".", 1)[-1].startswith("_"):
                continue
            module = importlib.import_module(info.name)
            for name in getattr(module, "__all__", ()):
                obj = getattr(module, name)
                if (inspect.isfunction(obj) or inspect.isclass(obj)) and \
                        getattr(obj, "__module__", "") == module.__name__:
                    yield f"{module.__name__}.{name}", obj


PUBLIC = sorted(public_objects(), key=lambda item: item[0])


def test_there_is_a_public_api():
    assert len(PUBLIC) > 30


@pytest.mark.parametrize(("name", "obj"), PUBLIC, ids=[name for name, _ in PUBLIC])
def test_public_objects_have_docstrings(name, obj):
    doc = inspect.getdoc(obj) or ""
    assert len(doc.splitlines()[0]) > 10, f"{name} needs a one-line summary"


def test_every_module_has_a_docstring():
    for package in (qcontrol, eye_vision):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            module = importlib.import_module(info.name)
            assert (module.__doc__ or "").strip(), f"{info.name} has no module docstring"


FUNCTIONS = [(name, obj) for name, obj in PUBLIC if inspect.isfunction(obj)]


@pytest.mark.parametrize(("name", "obj"), FUNCTIONS, ids=[name for name, _ in FUNCTIONS])
def test_public_functions_have_runnable_examples(name, obj):
    doc = inspect.getdoc(obj) or ""
    assert "Examples\n--------" in doc and ">>> " in doc, f"{name} needs an Examples section"


def _public_methods():
    """``(name, class, attribute, function)`` of every public method of a public class."""
    for name, cls in PUBLIC:
        if not inspect.isclass(cls):
            continue
        for attr, member in vars(cls).items():
            if attr.startswith("_"):
                continue
            function = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
            if inspect.isfunction(function):
                yield f"{name}.{attr}", cls, attr, function


METHODS = sorted(_public_methods(), key=lambda item: item[0])

#: Low-level I/O primitives: one Examples section in the class docstring calls every
#: listed method (checked by test_class_examples_exercise_the_exempt_methods) instead of
#: one section per method.  Class -> (methods, reason).
CLASS_EXAMPLE_COVERS = {
    "qcontrol.hardware.ports.Port": (
        ("read", "write", "close"),
        "typing.Protocol stubs of pyserial's interface; the example drives pyserial's loop://"),
    "qcontrol.hardware.ports.FdPort": (
        ("read", "write", "reset_input_buffer", "close"),
        "raw file-descriptor I/O; the example runs it on a pty and on a pipe pair"),
    "qcontrol.hardware.ports.LoopbackPort": (
        ("read", "write", "reset_input_buffer", "close"),
        "in-process wire to an emulator; one example shows a reply, a flush and the closed port"),
    "qcontrol.hardware.ports.FaultyPort": (
        ("read", "write", "reset_input_buffer", "close"),
        "pass-through wrapper of a port; its fault plan is the point, shown once"),
    "qcontrol.hardware.nifpga.NiFpgaTarget": (
        ("identify", "status", "upload", "arm", "start", "trigger", "stop", "executed_rows", "close"),
        "register and DMA-FIFO plumbing of an nifpga.Session; the example runs it on a fake session"),
}

#: Public methods that cannot run in a doctest at all.  Method -> reason.
NOT_RUNNABLE = {
    "qcontrol.hardware.nifpga.NiFpgaTarget.open": (
        "opens a real nifpga.Session on NI hardware (extra 'nifpga', absent here); its "
        "missing-extra ImportError is pinned in tests/test_hardware_nifpga.py"),
}

EXEMPT = {f"{cls}.{attr}" for cls, (attrs, _) in CLASS_EXAMPLE_COVERS.items() for attr in attrs}
EXEMPT |= set(NOT_RUNNABLE)
CHECKED_METHODS = [(name, function) for name, _, _, function in METHODS if name not in EXEMPT]


def _has_examples(doc: str) -> bool:
    return "Examples\n--------" in doc and ">>> " in doc


@pytest.mark.parametrize(("name", "function"), CHECKED_METHODS, ids=[name for name, _ in CHECKED_METHODS])
def test_public_methods_have_runnable_examples(name, function):
    assert _has_examples(inspect.getdoc(function) or ""), f"{name} needs an Examples section"


def test_the_exemptions_name_real_public_methods():
    names = {name for name, *_ in METHODS}
    assert EXEMPT <= names, f"stale exemptions: {sorted(EXEMPT - names)}"
    assert len(CHECKED_METHODS) > 90  # the exemptions stay a short list


@pytest.mark.parametrize("class_name", sorted(CLASS_EXAMPLE_COVERS))
def test_class_examples_exercise_the_exempt_methods(class_name):
    cls = dict(PUBLIC)[class_name]
    doc = inspect.getdoc(cls) or ""
    assert _has_examples(doc), f"{class_name} needs a class-level Examples section"
    examples = doc.split("Examples\n--------", 1)[1]
    calls = "\n".join(line for line in examples.splitlines() if line.lstrip().startswith((">>> ", "... ")))
    attrs, _reason = CLASS_EXAMPLE_COVERS[class_name]
    missing = [attr for attr in attrs if not re.search(rf"\.{attr}\(", calls)]
    assert not missing, f"the class example of {class_name} never calls {missing}"


def _is_protocol(cls: type) -> bool:
    return bool(getattr(cls, "_is_protocol", False))  # typing.is_protocol from Python 3.13


CLASSES = [(name, obj) for name, obj in PUBLIC if inspect.isclass(obj)
           and not issubclass(obj, (BaseException, enum.Enum)) and not _is_protocol(obj)]


@pytest.mark.parametrize(("name", "cls"), CLASSES, ids=[name for name, _ in CLASSES])
def test_public_classes_have_an_example(name, cls):
    docs = [inspect.getdoc(cls) or ""]
    for member in vars(cls).values():
        function = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
        if inspect.isfunction(function):
            docs.append(inspect.getdoc(function) or "")
    assert any(_has_examples(doc) for doc in docs), \
        f"{name} needs an Examples section in its docstring or in one of its methods'"


# ---------------------------------------------------------------------- layer order
#: bottom to top; an import may go down or sideways (same layer), never up
LAYERS = (
    ("qcontrol.plant", "qcontrol.profiles", "qcontrol.expressions", "qcontrol.timeline", "qcontrol.durations",
     "qcontrol.validate", "qcontrol.files",
     "qcontrol.allocation",
     "qcontrol.ticks", "qcontrol.version", "qcontrol.lazy", "qcontrol.transmissibility"),
    ("qcontrol.simulate", "qcontrol.metrics"),
    ("qcontrol.synth", "qcontrol.identification"),  # identification fits through simulate
    ("qcontrol.export", "qcontrol.hardware", "qcontrol.plots", "eye_vision"),
    # what composes everything and writes results
    ("qcontrol.scenario", "eye_vision.experiments", "qcontrol.report"),
    ("qcontrol.cli", "eye_vision.cli", "eye_vision.panorama.cli"),
)
#: package faces: they re-export from every layer and are imported by nobody inside
FACES = ("qcontrol", "eye_vision")


def _layer(module: str) -> int | None:
    best, depth = None, -1
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and prefix.count(".") > depth:
                best, depth = index, prefix.count(".")
    return best


def _module_imports() -> dict[str, set[str]]:
    """Every ``qcontrol``/``eye_vision`` module and the package modules it imports, lazy
    (function-level) imports included."""
    import ast

    root = Path(__file__).resolve().parents[1]
    modules: dict[str, set[str]] = {}
    for package in FACES:
        for path in sorted((root / package).rglob("*.py")):
            name = ".".join(path.relative_to(root).with_suffix("").parts)
            name = name.removesuffix(".__init__")
            found = set()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    found |= {a.name for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    # ``from qcontrol import metrics`` imports the module qcontrol.metrics
                    found |= ({f"{node.module}.{a.name}" for a in node.names}
                              if node.module in FACES else {node.module})
            modules[name] = {m for m in found if m.split(".")[0] in FACES}
    for name, targets in modules.items():  # importing a.b.c runs the package a.b's __init__ too
        parents = {t.rsplit(".", k)[0] for t in targets for k in range(1, t.count(".") + 1)}
        targets |= {p for p in parents if p in modules and p not in FACES and not name.startswith(p + ".")
                    and p != name}
    return modules


def test_every_module_has_a_layer():
    unplaced = [m for m in _module_imports() if m not in FACES and _layer(m) is None]
    assert not unplaced, f"modules outside LAYERS: {unplaced}"


def test_no_import_runs_up_the_layers():
    """plant/profiles/timeline -> simulate/metrics -> synth -> export/hardware/plots/
    eye_vision -> scenario -> cli (issue 8, finding 3): lazy imports count too."""
    upward = []
    for module, imports in _module_imports().items():
        if module in FACES:
            continue
        for target in imports:
            if target.rsplit(".", 1)[0] in FACES and _layer(target) is None:
                upward.append(f"{module} imports {target} from the package face")
            elif _layer(target) > _layer(module):
                upward.append(f"{module} (layer {_layer(module)}) imports {target} "
                              f"(layer {_layer(target)})")
    assert not upward, "\n".join(sorted(upward))


def test_no_import_circle():
    imports = _module_imports()
    edges = {m: {t for t in targets if t in imports and t != m and not m.startswith(t + ".")}
             for m, targets in imports.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [node])
    assert not cycles, "\n".join(cycles)


def test_argparse_lives_only_in_the_cli_layers():
    """Library packages never parse arguments (issue 8, finding 3)."""
    root = Path(__file__).resolve().parents[1]
    offenders = []
    for package in FACES:
        for path in sorted((root / package).rglob("*.py")):
            name = ".".join(path.relative_to(root).with_suffix("").parts)
            if _layer(name.removesuffix(".__init__")) == len(LAYERS) - 1:
                continue
            if "import argparse" in path.read_text(encoding="utf-8"):
                offenders.append(name)
    assert not offenders, f"argparse outside the CLI layer: {offenders}"
