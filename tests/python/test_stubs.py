"""The hand-kept stubs name what the extension module has, and nothing else."""

from __future__ import annotations

import ast
import pathlib

import ridectl
import ridectl._ridectl as ext

STUB = pathlib.Path(ridectl.__file__).with_name("_ridectl.pyi")


def test_stub_classes_and_functions_exist():
    tree = ast.parse(STUB.read_text())
    checked = 0
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            cls = getattr(ext, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"
                    checked += 1
        elif isinstance(node, ast.FunctionDef):
            assert callable(getattr(ext, node.name)), node.name
            checked += 1
    assert checked > 100
    public = {n for n in dir(ext) if not n.startswith("_")}
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    assert public <= stubbed | {"__version__"}, public - stubbed


def test_package_is_typed_and_documented():
    assert STUB.with_name("py.typed").exists()
    for name in ridectl.__all__:
        obj = getattr(ridectl, name)
        if callable(obj):
            assert obj.__doc__, name
    assert ridectl.__version__ == ext.__version__


def test_every_public_extension_name_has_a_docstring():
    missing = []
    for name in dir(ext):
        if name.startswith("_"):
            continue
        obj = getattr(ext, name)
        if not getattr(obj, "__doc__", None):
            missing.append(name)
        if isinstance(obj, type) and obj.__module__ != "ridectl":
            for attr, value in vars(obj).items():
                if not attr.startswith("_") and not getattr(value, "__doc__", None):
                    missing.append(f"{name}.{attr}")
    assert missing == []
