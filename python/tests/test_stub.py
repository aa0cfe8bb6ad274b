"""The stub _groundcal.pyi, which editors read, names what the module has and nothing else."""

import ast
import pathlib

import groundcal
from groundcal import _groundcal


def stub_names():
    stub = pathlib.Path(groundcal.__file__).with_name("_groundcal.pyi")
    tree = ast.parse(stub.read_text())
    names = set()
    members = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name if isinstance(n, ast.FunctionDef) else n.target.id
                                  for n in node.body
                                  if isinstance(n, (ast.FunctionDef, ast.AnnAssign))}
    return names, members


def test_the_stub_names_every_public_name_and_member():
    names, members = stub_names()
    public = {n for n in dir(_groundcal) if not n.startswith("_")} | {"__version__"}
    assert names == public
    for cls, stubbed in members.items():
        thing = getattr(_groundcal, cls)
        if issubclass(thing, Exception):
            continue
        actual = {n for n in dir(thing) if not n.startswith("_")}
        assert {n for n in stubbed if not n.startswith("_")} == actual, cls


def test_every_function_and_class_has_a_docstring():
    for name in dir(_groundcal):
        if name.startswith("_"):
            continue
        thing = getattr(_groundcal, name)
        if isinstance(thing, type):
            if not name.endswith("List") and not issubclass(thing, Exception):
                assert thing.__doc__, name
        elif callable(thing):
            # pybind11 puts the signature first: the text is what follows it.
            text = (thing.__doc__ or "").split("\n", 1)[-1].strip()
            assert text, name
