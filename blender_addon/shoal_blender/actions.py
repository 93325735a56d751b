"""One Action per animated object, its F-curves created for this Blender version, and keys
written in bulk.

Blender up to 4.3 keeps F-curves on the Action (``action.fcurves``). From 4.4 every Action is
slotted: F-curves live in the channelbag of a slot on a keyframe strip of a layer, and 5.0
removed ``action.fcurves`` altogether. ``new_action`` (then ``assign_action``) and
``new_object_action`` hide the difference and return a ``Channels`` whose ``add`` makes one
F-curve in a named group.
"""

import bpy
import numpy as np

from . import compat

#: Blender's own group name for an object's transform channels.
OBJECT_GROUP = "Object Transforms"


class Channels:
    """F-curve factory for one Action (legacy) or one slot's channelbag (4.4+)."""

    def __init__(self, action, channelbag=None, slot=None):
        self.action = action
        self.slot = slot
        self._bag = channelbag
        self._groups = {}

    def add(self, data_path, index, group):
        if self._bag is None:
            return self.action.fcurves.new(data_path, index=index, action_group=group)
        fcurve = self._bag.fcurves.new(data_path, index=index)
        grp = self._groups.get(group)
        if grp is None:
            grp = self._groups[group] = self._bag.groups.new(group)
        fcurve.group = grp
        return fcurve


def new_action(name, slot_name):
    """An Action for one object, not assigned yet (``assign_action``), its slot (named
    ``slot_name``) and channelbag made in Blender 4.4+. Make a school's Actions before its
    objects: adding a slot takes time in proportion to the objects in the file (Blender 5.0.1:
    19 us with 1,000 objects, 86 us with 5,000), so slots added fish by fish after the fish
    cost the square of the school."""
    action = bpy.data.actions.new(name)
    if not compat.SLOTTED_ACTIONS:
        action.id_root = 'OBJECT'
        return Channels(action)
    slot = action.slots.new(id_type='OBJECT', name=slot_name)
    strip = action.layers.new("Layer").strips.new(type='KEYFRAME')
    return Channels(action, strip.channelbag(slot, ensure=True), slot)


def assign_action(obj, channels):
    """Animate ``obj`` by the Action of ``channels`` (``new_action``), through its slot; returns
    ``channels``."""
    anim = obj.animation_data or obj.animation_data_create()
    # Assigning the Action picks its only, never-assigned slot. Assigning that same slot again
    # has crashed Blender 5.2.2, so only do it if needed.
    anim.action = channels.action
    slot = channels.slot
    if slot is not None and (anim.action_slot is None or anim.action_slot.handle != slot.handle):
        anim.action_slot = slot
    return channels


def new_object_action(obj, name):
    """Create an Action animating ``obj`` alone, assign it, and return its ``Channels``."""
    return assign_action(obj, new_action(name, obj.name))


def object_fcurves(action):
    """Every F-curve of an Action, whichever kind of Action it is."""
    if not compat.SLOTTED_ACTIONS:
        return list(action.fcurves)
    curves = []
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                curves.extend(bag.fcurves)
    return curves


def write_keys(fcurve, co):
    """Write keys in bulk: ``co`` is a C-contiguous float32 array of (frame, value) pairs."""
    points = fcurve.keyframe_points
    points.add(len(co) // 2)
    points.foreach_set("co", co)
    fcurve.update()  # sorts and computes the automatic Bezier handles


def interleave(frames, values):
    """(C, F) values and (F,) frames -> (C, 2F) float32 rows of frame, value, frame, value..."""
    values = np.asarray(values, dtype=np.float32)
    out = np.empty(values.shape[:-1] + (values.shape[-1], 2), dtype=np.float32)
    out[..., 0] = frames
    out[..., 1] = values
    return out.reshape(values.shape[:-1] + (-1,))
