"""Installing from the zip, what enabling registers, what a broken core says, and disabling."""

import importlib.util
import os
import re
import sys
import zipfile

import bpy
import numpy as np
import pytest

import helpers

HERE = os.path.dirname(os.path.abspath(__file__))


def test_zip_matches_this_python(zip_path):
    tag = "py%d%d" % sys.version_info[:2]
    assert os.path.basename(zip_path).endswith("-%s.zip" % tag)
    kind = "ext" if bpy.app.version >= (4, 2, 0) else "addon"
    assert "-%s-" % kind in os.path.basename(zip_path)
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
    prefix = "" if kind == "ext" else "shoal_blender/"
    assert prefix + "__init__.py" in names
    assert prefix + "shoal/__init__.py" in names
    cores = [n for n in names if re.match(re.escape(prefix) + r"shoal/_core\..*\.so$", n)]
    assert cores == [prefix + "shoal/_core.cpython-%d%d-x86_64-linux-gnu.so" % sys.version_info[:2]]


def test_zips_are_made_for_the_blenders_that_run_them(tmp_path):
    """Per compiled module, the zips some Blender can run: no classic add-on for CPython 3.14
    (the Blenders that install classic add-ons, 3.4 - 4.1, run 3.10 and 3.11), and each
    extension's manifest gives the Blenders whose Python it fits (the max: the first it is not
    for)."""
    path = os.path.join(os.path.dirname(os.path.dirname(HERE)), "blender_addon", "build_zips.py")
    spec = importlib.util.spec_from_file_location("build_zips", path)
    build_zips = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_zips)
    made = {}
    for tag in ("311", "314"):
        core = tmp_path / ("_core.cpython-%s-x86_64-linux-gnu.so" % tag)
        core.write_bytes(b"")  # build_zips reads the Python from the name only
        made[tag] = [os.path.basename(p) for p in build_zips.build(str(core), str(tmp_path / "dist"), "both")]
    version = build_zips.addon_version()
    assert made == {"311": ["shoal_blender-%s-addon-py311.zip" % version, "shoal_blender-%s-ext-py311.zip" % version],
                    "314": ["shoal_blender-%s-ext-py314.zip" % version]}
    for tag, lines in (("311", ['blender_version_min = "4.2.0"', 'blender_version_max = "5.1.0"']),
                       ("314", ['blender_version_min = "5.1.0"'])):
        with zipfile.ZipFile(tmp_path / "dist" / ("shoal_blender-%s-ext-py%s.zip" % (version, tag))) as zf:
            manifest = zf.read("blender_manifest.toml").decode()
        assert [l for l in manifest.splitlines() if l.startswith("blender_version_")] == lines, manifest
    with pytest.raises(SystemExit, match="no Blender that installs classic add-ons"):
        build_zips.build(str(tmp_path / "_core.cpython-314-x86_64-linux-gnu.so"), str(tmp_path / "x"), "addon")


def test_installed_into_the_clean_user_configuration(addon):
    user_dirs = [os.environ[k] for k in ("BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS",
                                         "BLENDER_USER_CONFIG") if os.environ.get(k)]
    assert user_dirs, "run.py sets a clean user configuration"
    path = os.path.realpath(addon.__file__)
    assert any(path.startswith(os.path.realpath(d) + os.sep) for d in user_dirs), path
    expected = "bl_ext.user_default.shoal_blender" if bpy.app.version >= (4, 2, 0) else "shoal_blender"
    assert addon.__name__ == expected


def test_enable_registers_operators_settings_and_panel(addon):
    assert hasattr(bpy.ops.shoal, "bake_school") and hasattr(bpy.ops.shoal, "clear_school")
    assert hasattr(bpy.types, "SHOAL_PT_school")
    assert isinstance(bpy.context.scene.shoal, bpy.types.PropertyGroup)
    rna = bpy.ops.shoal.bake_school.get_rna_type()
    assert rna.bl_rna.identifier == "SHOAL_OT_bake_school"
    assert {'REGISTER', 'UNDO'} <= set(bpy.types.SHOAL_OT_bake_school.bl_options)


def test_properties_mirror_school_params(addon, core):
    """Every parameter of the core is a scene setting and an operator property, with the core's
    default, range, unit and description."""
    settings_rna = bpy.types.Scene.bl_rna.properties["shoal"].fixed_type.bl_rna
    op_rna = bpy.ops.shoal.bake_school.get_rna_type()
    for row in core.SchoolParams.fields():
        name = row["name"]
        prop = settings_rna.properties[name]
        assert name in op_rna.properties, name
        assert prop.description and row["doc"][:20].lower() in prop.description.lower(), name
        if row["type"] == "real":
            assert prop.type == 'FLOAT'
            assert prop.default == pytest.approx(row["default"], rel=1e-6)
            assert prop.hard_min == pytest.approx(row["min"], rel=1e-6)
            assert prop.hard_max == pytest.approx(row["max"], rel=1e-6)
        else:
            assert prop.type == 'INT'
            assert prop.default == row["default"]
            assert prop.hard_min == row["min"]
            assert prop.hard_max == min(row["max"], 2**31 - 1)
        unit = row["unit"]
        if unit == "m":
            assert prop.unit == 'LENGTH'
        elif unit == "rad":
            assert prop.unit == 'ROTATION'
        elif unit == "s":
            assert prop.subtype == 'TIME_ABSOLUTE'
        elif unit not in ("", "fish", "fraction"):
            assert "(%s)" % unit in prop.name, (name, prop.name)
        # The range the tooltip gives is the one the property takes, in the units it shows.
        if unit == "rad":
            assert "Range %g - %g degrees" % (round(np.degrees(row["min"]), 1), round(np.degrees(row["max"]), 1)) \
                in prop.description, prop.description
        elif row["type"] != "real":
            assert "Range %d - %d" % (row["min"], min(row["max"], 2**31 - 1)) in prop.description, prop.description
    assert settings_rna.properties["spacing"].description.startswith("a1: "), "the model's symbol, as written"
    assert settings_rna.properties["drag"].description[:1].isupper()
    seed_max = next(r["max"] for r in core.SchoolParams.fields() if r["name"] == "seed")
    seed = settings_rna.properties["seed"].description
    assert "Blender's integer properties end there; the core takes up to %d" % seed_max in seed, seed
    assert settings_rna.properties["predator_radius"].hard_max == core.MAX_COORDINATE
    for name in ("boundary_center", "spawn_center"):
        prop = settings_rna.properties[name]
        assert (prop.hard_min, prop.hard_max) == (-core.MAX_COORDINATE, core.MAX_COORDINATE), name


def test_interface_text_reads_as_it_should(addon):
    """Tooltips on one line (a class's two-line docstring showed its newline and indentation),
    labels in title case with "of" small, angles to a tenth of a degree (180.482 was shown)."""
    ops = [getattr(bpy.ops.shoal, n).get_rna_type() for n in dir(bpy.ops.shoal)]
    assert {"SHOAL_OT_apply_preset", "SHOAL_OT_save_metrics_plot", "SHOAL_OT_save_metrics_json"} <= \
        {o.identifier for o in ops}
    settings = bpy.types.Scene.bl_rna.properties["shoal"].fixed_type.bl_rna
    texts = [(o.identifier, o.description) for o in ops]
    texts += [(o.identifier + "." + p.identifier, p.description) for o in ops for p in o.properties]
    texts += [(p.identifier, p.description) for p in settings.properties]
    assert [(n, t) for n, t in texts if "\n" in t or "  " in t] == []
    assert settings.properties["field_of_view"].name.startswith("Field of View")
    assert "Range 0 - 180.5 degrees" in settings.properties["heading_spread"].description
    assert "Range 0 - 80.2 degrees" in settings.properties["max_pitch"].description


def _broken_zip(zip_path, tmp_path, mode):
    """A copy of the zip whose compiled core is missing, or named for another Python."""
    out = tmp_path / ("broken-%s-%s" % (mode, os.path.basename(zip_path)))
    with zipfile.ZipFile(zip_path) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            name = item.filename
            if "/_core." in name and name.endswith(".so"):
                if mode == "missing":
                    continue
                name = re.sub(r"cpython-\d+", "cpython-399", name)
            dst.writestr(name, src.read(item.filename))
    return out


@pytest.mark.parametrize("mode", ["wrong-python", "missing"])
def test_broken_core_says_why_instead_of_a_traceback(zip_path, tmp_path, mode):
    broken = _broken_zip(zip_path, tmp_path, mode)
    env = {k: str(tmp_path / k.lower()) for k in
           ("BLENDER_USER_CONFIG", "BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS")}
    for d in env.values():
        os.makedirs(d, exist_ok=True)
    r = helpers.run_blender(os.path.join(HERE, "scripts", "enable_zip.py"), [broken], env=env)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "SHOAL_ENABLED has_bake=False has_notice=True" in out, out
    assert [t for t in helpers.tracebacks(out) if "shoal" in t] == []
    here = "Python %d.%d" % sys.version_info[:2]
    assert here in out and ("-py%d%d.zip" % sys.version_info[:2]) in out, out
    if mode == "wrong-python":
        assert "built for CPython 3.99" in out, out
    else:
        assert "no compiled module" in out, out
    # The command line says the same in one line and exits 3.
    cli = os.path.join(r.stdout.split("SHOAL_ADDON_DIR ")[1].split()[0], "cli.py")
    r = helpers.run_blender(cli, ["--fish", "3"], env=env)
    errors = [l for l in r.stderr.splitlines() if l.startswith("shoal: error:")]
    assert r.returncode == 3, r.stdout + r.stderr
    assert len(errors) == 1, r.stderr
    assert "CPython" in errors[0] or "compiled module" in errors[0], errors
    assert r.stderr.count("It needs the shoal_blender zip built for") == 1, r.stderr  # said once


@pytest.mark.last
def test_disable_unregisters_everything(addon):
    helpers.disable(addon.__name__)
    assert not hasattr(bpy.types, "SHOAL_OT_bake_school")
    assert not hasattr(bpy.types, "SHOAL_PT_school")
    assert not hasattr(bpy.types.Scene, "shoal")
