"""The type stubs of the compiled module name what the module has."""

import ast
import pathlib

import shoal
import shoal._core as core

STUB = pathlib.Path(shoal.__file__).with_name("_core.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def stub_class(name):
    return next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == name)


def test_every_parameter_is_in_the_stub():
    cls = stub_class("SchoolParams")
    names = {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)}
    assert {row["name"] for row in shoal.SchoolParams.fields()} | {"boundary", "boundary_center", "boundary_size", "spawn_center"} == names


def test_every_public_member_is_in_the_stub():
    for name in ("School", "Obstacles", "SchoolParams"):
        cls = stub_class(name)
        stubbed = {n.name for n in cls.body if isinstance(n, ast.FunctionDef)} | \
                  {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)}
        real = {m for m in dir(getattr(core, name)) if not m.startswith("_")}
        assert real <= stubbed, (name, real - stubbed)
    functions = {n.name for n in stub_tree().body if isinstance(n, ast.FunctionDef)}
    real = {m for m in dir(core) if not m.startswith("_") and callable(getattr(core, m)) and not isinstance(getattr(core, m), type)}
    assert real <= functions, real - functions
