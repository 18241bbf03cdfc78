"""Meta-tests: the house rules every public function and class follows."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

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
