"""What a bake records on its school's collection: ``shoal_settings``, everything it was given,
as ``shoal.bake_school`` takes it (the frames and rate included).

The scene's settings (``scene.shoal``) are one set for all its schools, those of its last bake;
a school's record is its own, so ``bake_school(**coll["shoal_settings"].to_dict())`` bakes one
of several schools again as it was.
"""

from . import properties

#: The custom property of a school's collection that holds its record.
RECORD = "shoal_settings"

#: Operator string property -> the scene setting (a pointer) it stands for.
REFERENCES = {
    "obstacle_collection": "collections", "container_object": "objects",
    "predator_collection": "collections", "goal_object": "objects",
}

#: The operator's properties that the Adjust Last Operation panel shows after a bake and that
#: a school's collection records of it (with the frames and body object: ``recorded_settings``).
RECORDED = properties.PARAM_NAMES + ("warmup", "school_name", "body", "spawn",
                                     "predator_radius", "store_metrics") + tuple(REFERENCES)


def split_names(text):
    """Object names from a comma-separated string."""
    return tuple(n.strip() for n in text.split(",") if n.strip())


def recorded_settings(request, updates):
    """What a bake was given, as ``bake_school`` takes it: the scene's settings are one set
    for every school of the scene, so ``bake_school(**coll["shoal_settings"].to_dict())`` is
    how one of several schools is baked again as it was."""
    out = {n: list(updates[n]) if isinstance(updates[n], tuple) else updates[n]
           for n in RECORDED}
    out.update(predator_objects=", ".join(updates["predator_objects"]),
               body_object=request.body_object, frame_start=int(request.frame_start),
               frame_end=int(request.frame_end), fps=float(request.fps))
    return out
