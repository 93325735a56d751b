"""Fixtures for the tests inside Blender: the add-on installed from its zip into the clean user
configuration that run.py was started with, and an empty scene for every test."""

import importlib
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

import helpers  # noqa: E402


def pytest_collection_modifyitems(config, items):
    """Tests marked ``last`` (disabling the add-on) run after all the others."""
    items.sort(key=lambda item: item.get_closest_marker("last") is not None)


def pytest_report_header(config):
    return "Blender %s, Python %s, zip %s" % (
        bpy.app.version_string, sys.version.split()[0], os.environ.get("SHOAL_TEST_ZIP"))


@pytest.fixture(scope="session")
def zip_path():
    path = os.environ.get("SHOAL_TEST_ZIP")
    if not path or not os.path.isfile(path):
        pytest.fail("SHOAL_TEST_ZIP must name the add-on zip to test (run tests/blender/run.py)")
    return path


@pytest.fixture(scope="session")
def addon(zip_path):
    """The installed, enabled add-on's package (classic or extension)."""
    name = helpers.install(zip_path)
    assert hasattr(bpy.types, "SHOAL_OT_bake_school"), "enabling the add-on registered nothing"
    return importlib.import_module(name)


@pytest.fixture
def core(addon):
    """The core package embedded in the add-on."""
    return importlib.import_module(addon.__name__ + ".shoal")


@pytest.fixture(autouse=True)
def empty_scene():
    helpers.empty_scene()
    yield


@pytest.fixture
def scene(addon):
    return bpy.context.scene
