"""What Blender plays back is what the core simulated, read from Blender's own evaluated pose:
the snout leads along the path, and the tail tip swings at the core's tail-beat frequency with
the core's amplitude (peak to peak 0.1 - 0.3 body lengths at cruise)."""

import bpy
import numpy as np

import helpers

FPS = 24.0
FRAMES = 144
# Calm cruising fish (no random heading drift, all starting parallel): the swing measured is
# the swimming wave's, not a turn's bend.
CALM = dict(count=4, seed=5, wander=0.0, heading_spread=0.0)


def bake_and_read(core, params):
    assert bpy.ops.shoal.bake_school(frame_start=1, frame_end=FRAMES, body='NONE', warmup=2.0,
                                     **params) == {'FINISHED'}
    traj = core.simulate(core.SchoolParams(**params), FRAMES, fps=FPS, warmup=2.0)
    fish = helpers.fish_objects()
    location, snout, tail = helpers.evaluated_pose(fish, range(1, FRAMES + 1))
    return traj, location, snout, tail


def test_evaluated_tail_tip_is_the_cores_forward_kinematics(core, scene):
    traj, location, _, tail = bake_and_read(core, dict(count=6, seed=2))
    fk = helpers.forward_kinematics(traj.bone_angles, traj.bone_lengths, traj.body_lengths,
                                    core.SNOUT_OFFSET)
    np.testing.assert_allclose(tail[..., :2], fk, atol=2e-5)
    np.testing.assert_allclose(tail[..., 2], 0.0, atol=1e-6)  # bends about the dorsal axis only
    np.testing.assert_allclose(location, traj.positions, atol=1e-5)


def test_snout_leads_in_the_direction_of_travel(core, scene):
    traj, location, snout, _ = bake_and_read(core, dict(count=6, seed=2))
    ahead = snout - location
    velocity = np.gradient(location, axis=0) * FPS
    cos = np.einsum("fnk,fnk->fn", ahead, velocity) / (
        np.linalg.norm(ahead, axis=2) * np.linalg.norm(velocity, axis=2))
    assert np.median(cos) > 0.99 and cos.min() > 0.9, (np.median(cos), cos.min())
    # The snout sits SNOUT_OFFSET body lengths ahead of the origin.
    np.testing.assert_allclose(np.linalg.norm(ahead, axis=2) / traj.body_lengths,
                               core.SNOUT_OFFSET, rtol=0.05)


def test_tail_beats_at_the_cores_frequency_and_amplitude(core, scene):
    traj, _, _, tail = bake_and_read(core, CALM)
    fk = helpers.forward_kinematics(traj.bone_angles, traj.bone_lengths, traj.body_lengths,
                                    core.SNOUT_OFFSET)
    for i in range(CALM["count"]):
        f_core = float(np.mean(traj.tail_beat_frequency[:, i]))
        period = int(round(FPS / f_core))
        lateral = helpers.high_pass(tail[:, i, 1], period)
        f_blender = helpers.dominant_frequency(lateral, FPS, 0.5 * f_core, 2.0 * f_core)
        assert abs(f_blender - f_core) < 0.05 * f_core, (i, f_blender, f_core)
        swing = helpers.cycle_swing(lateral, period)  # body lengths: the rig is unit-length
        assert 0.1 <= swing <= 0.3, (i, swing)
        core_swing = helpers.cycle_swing(helpers.high_pass(fk[:, i, 1], period), period)
        assert abs(swing - core_swing) < 1e-3, (i, swing, core_swing)
