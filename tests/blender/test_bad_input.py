"""Bad settings: an ERROR report, CANCELLED, and the scene exactly as it was."""

import math

import bpy
import pytest

import helpers

BAD = [
    (dict(count=0), "count"),
    (dict(body_length=-1.0), "body_length"),
    (dict(body_length=math.nan), "body_length"),
    (dict(swimming_number=50.0), "swimming_number"),
    (dict(min_speed=5.0, max_speed=1.0), "min_speed"),
    (dict(frame_start=10, frame_end=5), "frame_end"),
    (dict(fps=0.0), "fps"),
    (dict(warmup=-1.0), "warmup"),
    (dict(school_name=""), "school_name"),
    (dict(body='OBJECT', body_object="no such object"), "body_object"),
]


def _ids(case):
    return ",".join("%s=%s" % kv for kv in case[0].items())


@pytest.mark.parametrize("kw,named", BAD, ids=[_ids(c) for c in BAD])
def test_bad_settings_leave_the_scene_untouched(scene, kw, named):
    args = dict(count=3, frame_start=1, frame_end=12)
    args.update(kw)
    before = helpers.snapshot()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.shoal.bake_school(**args)
    assert named in str(err.value)
    assert helpers.snapshot() == before


def test_bad_settings_keep_the_previous_bake(scene):
    assert bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12) == {'FINISHED'}
    before = helpers.snapshot()
    with pytest.raises(RuntimeError):
        bpy.ops.shoal.bake_school(count=3, frame_start=1, frame_end=12, max_speed=-2.0)
    assert helpers.snapshot() == before


class _Call:
    """Stands in for the operator instance, to see what ``execute`` returns and reports (in
    Blender an ERROR report makes ``bpy.ops`` raise, which hides the return value)."""

    def __init__(self, op_class, **given):
        self._given = given
        self.reports = []
        self.properties = self
        rna = bpy.ops.shoal.bake_school.get_rna_type()
        self._defaults = {p.identifier: getattr(p, "default", None) for p in rna.properties}
        self._class = op_class

    def is_property_set(self, name):
        return name in self._given

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return self._given.get(name, self._defaults.get(name))

    def report(self, kind, message):
        self.reports.append((set(kind), message))


def test_execute_reports_error_and_returns_cancelled(scene):
    before = helpers.snapshot()
    call = _Call(bpy.types.SHOAL_OT_bake_school, count=3, body_length=0.0)
    result = bpy.types.SHOAL_OT_bake_school.execute(call, bpy.context)
    assert result == {'CANCELLED'}
    assert [k for k, _ in call.reports] == [{'ERROR'}]
    assert "body_length" in call.reports[0][1]
    assert helpers.snapshot() == before


def test_clear_of_an_unknown_school_is_cancelled(scene):
    assert bpy.ops.shoal.clear_school(school_name="Nothing") == {'CANCELLED'}
