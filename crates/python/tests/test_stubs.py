"""The type stubs describe the module: every public name of one is in the other, with the
methods and properties of each class, and the installed package ships them."""

import ast
import inspect
from pathlib import Path

import rollgrasp

STUB = Path(__file__).resolve().parents[1] / "rollgrasp.pyi"


def stub_tree():
    return ast.parse(STUB.read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_every_public_name_is_in_the_stub_and_back():
    tree = stub_tree()
    stubbed = {
        node.name
        for node in tree.body
        if isinstance(node, (ast.ClassDef, ast.FunctionDef))
    }
    runtime = public(n for n in dir(rollgrasp) if not inspect.ismodule(getattr(rollgrasp, n)))
    runtime.discard("rollgrasp")
    assert public(stubbed) == runtime - {"__version__"}


def test_every_class_member_is_in_the_stub():
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(rollgrasp, node.name)
        stubbed = set()
        for item in node.body:
            if isinstance(item, ast.FunctionDef):
                stubbed.add(item.name)
            elif isinstance(item, ast.AnnAssign):
                stubbed.add(item.target.id)
        own = public(vars(cls))
        if issubclass(cls, BaseException):
            # Every error carries `code`; the subclasses inherit it from the base.
            own = {"code"} if cls is rollgrasp.RollgraspError else set()
        assert own <= stubbed, (node.name, own - stubbed)


def test_the_package_ships_the_stubs_and_the_typed_marker():
    package = Path(rollgrasp.__file__).parent
    assert (package / "py.typed").exists()
    assert (package / "__init__.pyi").read_text() == STUB.read_text()
