"""A slow, readable numpy version of the school model: the oracle the C++ core is tested against.

It restates the equations from the paper and the choices documented in cpp/ (steering.h,
motion.h, swim_wave.cpp) in float64 with brute-force neighbour search over every pair. It
shares no code with the core: where the two disagree, one of them is wrong.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi
TURNING_SPEED_FLOOR = 0.05  # L/s
# The room the least clearance keeps between two bodies besides (L, cpp/neighbour_kernel.h).
CLEARANCE_ROOM = 0.04


# --- counter-based random numbers (cpp/random.h) ------------------------------------------

_M64 = (1 << 64) - 1


def _mix64(z: int) -> int:
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def random_bits(seed: int, stream: int, counter: int) -> int:
    z = _mix64((seed + 0x9E3779B97F4A7C15) & _M64)
    z = _mix64(z ^ ((stream * 0xD1B54A32D192ED03) & _M64))
    return _mix64(z ^ ((counter * 0x8CB92BA72F3D8DD7) & _M64))


def random_uniform(seed: int, stream: int, counter: int) -> float:
    return (random_bits(seed, stream, counter) >> 11) * 2.0**-53


def random_box_muller_normals(seed: int, stream: int, counter: int) -> tuple:
    """The heading noise: Box-Muller from two 24-bit uniforms (motion_kernel_impl.h, wander_uniforms)."""
    u1 = 1.0 - (random_bits(seed, stream, counter) >> 40) * 2.0**-24
    u2 = (random_bits(seed, stream, counter + 1) >> 40) * 2.0**-24
    r = np.sqrt(-2.0 * np.log(u1))
    return r * np.cos(TWO_PI * u2), r * np.sin(TWO_PI * u2)


def random_normal(seed: int, stream: int, counter: int) -> float:
    """Box-Muller's first normal in double (random_normal: the spawn)."""
    u1 = 1.0 - random_uniform(seed, stream, counter)
    u2 = random_uniform(seed, stream, counter + 1)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(TWO_PI * u2)


# --- steering (cpp/steering.h) -------------------------------------------------------------

def boundary_push(x: np.ndarray, heading: np.ndarray, lengths: np.ndarray, p) -> np.ndarray:
    """Walls push a fish back in proportion to how deep it is in the margin (m/s^2)."""
    push = np.zeros_like(x)
    margin = p.boundary_margin * lengths[:, None]
    centre = np.array(p.boundary_center)
    size = np.array(p.boundary_size)
    if p.boundary == "box":
        low = x - (centre - size)
        high = (centre + size) - x
        push += np.where(low < margin, p.boundary_strength * (margin - low), 0.0)
        push -= np.where(high < margin, p.boundary_strength * (margin - high), 0.0)
    elif p.boundary == "sphere":
        out = x - centre
        rho = np.linalg.norm(out, axis=1, keepdims=True)
        clearance = size[0] - rho
        inside_margin = (clearance < margin) & (rho > 0)
        push -= np.where(inside_margin, p.boundary_strength * (margin - clearance) / np.where(rho > 0, rho, 1) * out, 0.0)
    # The part that brakes the fish is applied across its heading too, so it turns along the wall.
    against = -(push * heading).sum(axis=1)
    across = push + against[:, None] * heading
    n = np.linalg.norm(across, axis=1)
    head_on = n <= 1e-6 * np.maximum(against, 0)
    left = np.stack([-heading[:, 1], heading[:, 0], np.full(len(heading), 1e-3)], axis=1)
    left /= np.linalg.norm(left, axis=1, keepdims=True)
    across = np.where(head_on[:, None], left, across / np.where(n > 0, n, 1)[:, None])
    return push + np.where((against > 0)[:, None], against[:, None] * across, 0.0)


# How strongly the closest point between nearly parallel body axes is pulled toward fish i's
# snout (kParallelPull, neighbour_kernel_impl.h).
PARALLEL_PULL = 1e-4


def axis_gaps(r, heading, lengths):
    """gap[i, j]: from the closest point of fish i's body axis to the closest point of fish j's,
    for r[i, j] = x_j - x_i (Ericson 2005, 5.1.9, for every pair at once)."""
    p1 = (0.3 * lengths)[:, None, None] * heading[:, None, :]
    d1 = -lengths[:, None, None] * heading[:, None, :]
    p2 = r + (0.3 * lengths)[None, :, None] * heading[None, :, :]
    d2 = -lengths[None, :, None] * heading[None, :, :]
    w = p1 - p2
    a = (lengths**2)[:, None]
    e = (lengths**2)[None, :]
    b = (d1 * d2).sum(axis=2)
    c = (d1 * w).sum(axis=2)
    f = (d2 * w).sum(axis=2)
    # The lines' closest point regularised toward fish i's snout where the axes are nearly
    # parallel: the least of |w + s d1 - t d2|^2 + PARALLEL_PULL a s^2 (neighbour_kernel_impl.h).
    s = np.clip((b * f - c * e) / ((1 + PARALLEL_PULL) * a * e - b * b), 0, 1)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    return (p2 + t[:, :, None] * d2) - (p1 + s[:, :, None] * d1), 0.3 - s


def pair_geometry(x, heading, lengths, p):
    """What every pair's terms start from: r[i, j] = x_j - x_i, d^2, d, r_hat, who senses whom
    (within the perception radius, none at distance zero), and the gap between the body axes
    now (snout 0.3 l ahead, tail 0.7 l behind) with how far ahead on fish i's axis it is, its
    length, and the unit vector away from fish j (along r_hat where the axes touch)."""
    r = x[None, :, :] - x[:, None, :]
    d2 = (r**2).sum(axis=2)
    radius = p.perception_radius * lengths
    sensed = (d2 <= (radius**2)[:, None]) & (d2 > 0)
    np.fill_diagonal(sensed, False)
    d = np.sqrt(d2)
    r_hat = np.divide(r, d[:, :, None], out=np.zeros_like(r), where=d[:, :, None] > 0)
    gap, ahead = axis_gaps(r, heading, lengths)
    g_now = np.linalg.norm(gap, axis=2)
    personal_radius = p.collision_distance * lengths[:, None]
    away = np.where((g_now > 1e-6 * personal_radius)[:, :, None], gap / np.where(g_now > 0, g_now, 1)[:, :, None], r_hat)
    return r, d2, d, r_hat, sensed, ahead, g_now, away


def steering_requests(x, heading, speed, lengths, p, predators=()):
    """Every fish's four requests (collision, boundary, alignment, schooling), m/s^2, among
    ``predators`` ((centre, radius) pairs, m)."""
    n = len(x)
    r, d2, d, r_hat, sensed, ahead, g_now, away = pair_geometry(x, heading, lengths, p)

    optimal = p.optimal_distance * lengths
    # Nearest neighbour in every direction, and the seed's pair force f(r) = (|r| - D) r_hat.
    d2_sensed = np.where(sensed, d2, np.inf)
    nearest = d2_sensed.argmin(axis=1)
    has = sensed.any(axis=1)
    d_near = np.sqrt(d2_sensed[np.arange(n), nearest])
    r_near = r[np.arange(n), nearest]
    spring = np.where(has[:, None], p.spacing * ((d_near - optimal) / np.where(has, d_near, 1))[:, None] * r_near, 0.0)
    repels = has & (d_near < optimal)

    # Personal space, measured between the body axes. Depth from the smaller gap, now or 0.25 s
    # on at the current velocities; direction and place of the push from the gap now.
    velocity = speed[:, None] * heading
    closing = 0.25 * (velocity[None, :, :] - velocity[:, None, :])
    gap_later, _ = axis_gaps(r + closing, heading, lengths)
    g = np.minimum(g_now, np.linalg.norm(gap_later, axis=2))
    personal_radius = p.collision_distance * lengths[:, None]
    depth = np.where(sensed & (g < personal_radius), 1 - g / personal_radius, 0.0)
    push = -away * depth[:, :, None]
    # The push across the body fades out as the contact moves behind the reference point.
    along_push = (push * heading[:, None, :]).sum(axis=2, keepdims=True) * heading[:, None, :]
    weight = np.clip((ahead + 0.1) / 0.2, 0, 1)[:, :, None]
    push = along_push + weight * (push - along_push)
    personal = push.sum(axis=1)
    along = (r * heading[:, None, :]).sum(axis=2)
    collision = p.avoidance * lengths[:, None] * personal + np.where(repels[:, None], spring, 0.0)

    boundary = boundary_push(x, heading, lengths, p)

    # Vision: everything but the blind sector behind.
    cos_half = np.cos(np.radians(p.field_of_view) / 2)
    visible = sensed & (along >= d * cos_half)
    count = visible.sum(axis=1)
    heading_sum = (visible[:, :, None] * heading[None, :, :]).sum(axis=1)
    norm = np.linalg.norm(heading_sum, axis=1)
    cruise = p.cruise_speed * lengths
    aligned = (count > 0) & (norm > 1e-6)
    best = np.divide(heading_sum, norm[:, None], out=np.zeros_like(heading_sum), where=aligned[:, None])
    alignment = np.where(aligned[:, None], p.alignment * cruise[:, None] * (best - heading), 0.0)

    pair = (d - optimal[:, None])[:, :, None] * r_hat * visible[:, :, None]
    schooling = np.where(count[:, None] > 0, p.attraction * pair.sum(axis=1) / np.maximum(count, 1)[:, None], 0.0)
    schooling += np.where(~repels[:, None], spring, 0.0)

    # Centring: slack within the radius the school would fill at its optimal spacing.
    centre = x.mean(axis=0)
    school_radius = p.centring_slack * p.optimal_distance * lengths.mean() * np.cbrt(3 * n / (4 * np.pi))
    inward = centre - x
    dist = np.linalg.norm(inward, axis=1)
    pull = np.where(dist > school_radius, p.centring * (dist - school_radius) / np.where(dist > 0, dist, 1), 0.0)
    schooling += pull[:, None] * inward
    schooling += p.anchoring * (np.array(p.spawn_center) - x)
    schooling = short_of_predators(x, lengths, schooling, predators, p)
    return collision, boundary, alignment, schooling, sensed.sum(axis=1)


def short_of_predators(x, lengths, pull, predators, p):
    """``pull`` less its part toward each predator within reaction distance, all of it from half
    that distance in (cpp/surroundings.h)."""
    pull = pull.copy()
    for centre, radius in predators:
        toward = np.asarray(centre, float) - x
        distance = np.linalg.norm(toward, axis=1)
        threat = np.clip(1 - (distance - radius) / (p.predator_reaction_distance * lengths), 0, 1)
        u = toward / distance[:, None]
        inward = np.maximum((pull * u).sum(axis=1), 0.0)
        pull -= (np.minimum(1.0, 2 * threat) * inward)[:, None] * u
    return pull


def body_reach(a, h, p):
    """How far an upright elliptic body (p.body_width x p.body_depth) round the axis h reaches
    along the unit vector a (per unit length): the support function sqrt(w^2 (a . side)^2 +
    h^2 (a . up)^2), up the world's z made square to h (a fish swimming straight up or down as
    deep all round)."""
    up = np.array([0.0, 0.0, 1.0]) - h[..., 2:3] * h
    level = np.linalg.norm(up, axis=-1)
    up_part = np.divide((a * up).sum(axis=-1), level, out=np.ones(np.broadcast_shapes(a.shape, h.shape)[:-1]),
                        where=level**2 > 1e-6)
    up2 = np.minimum(up_part**2, 1.0)
    return np.sqrt((p.body_width / 2) ** 2 * (1 - up2) + (p.body_depth / 2) ** 2 * up2)


def separation(x, heading, lengths, p):
    """Each fish's move out of bodies closer than the least clearance now (m): half the shortfall
    of each such pair, straight away from the other fish (cpp/neighbour_kernel_impl.h), the sum
    kept to at most half the collision distance (cpp/motion_kernel_impl.h)."""
    *_, sensed, _, g_now, away = pair_geometry(x, heading, lengths, p)
    clearance = (body_reach(away, heading[:, None, :], p) * lengths[:, None] +
                 body_reach(away, heading[None, :, :], p) * lengths[None, :] + CLEARANCE_ROOM * lengths[:, None])
    clearance = np.minimum(clearance, p.collision_distance * lengths[:, None])
    shortfall = np.where(sensed & (g_now < clearance), 0.5 * (clearance - g_now), 0.0)
    move = -(away * shortfall[:, :, None]).sum(axis=1)
    # At most half the collision distance in all: the most one contact can ask.
    most = 0.5 * p.collision_distance * lengths
    size = np.linalg.norm(move, axis=1)
    return move * np.where(size > most, most / np.where(size > most, size, 1.0), 1.0)[:, None]


def allocate(requests, budget):
    """Reynolds' prioritised allocation: whole requests while the budget lasts, then a part."""
    total = np.zeros_like(requests[0])
    left = budget.astype(np.float64).copy()
    open_ = np.ones(len(budget), dtype=bool)
    for request in requests:
        m = np.linalg.norm(request, axis=1)
        fits = open_ & (m <= left)
        partial = open_ & ~fits
        total += np.where(fits[:, None], request, 0.0)
        total += np.where(partial[:, None], request * (left / np.where(m > 0, m, 1))[:, None], 0.0)
        left = np.where(fits, left - m, left)
        open_ = fits
    return total


# --- threat (cpp/surroundings.h, cpp/coefficients.h) -----------------------------------------

def senses_predator(x, lengths, predators, p):
    """Whether any fish has a predator's surface within its reaction distance; predators are
    (position, radius) pairs, m."""
    return any(bool(np.any(np.linalg.norm(x - np.asarray(c, float), axis=1) - r < p.predator_reaction_distance * lengths))
               for c, r in predators)


def next_threat(threat, sensed, dt, p):
    """The school's threat level after a substep: 1 if a fish sensed a predator, else decayed."""
    return 1.0 if sensed else threat * np.exp(-dt / p.threat_memory)


class _Params:
    def __init__(self, fields):
        self.__dict__.update(fields)


def under_threat(p, threat):
    """The parameters a school steers by at threat level `threat`: the optimal distance shrunk
    by threat_compaction * threat; attraction, centring and anchoring 1 + threat_cohesion *
    threat times as strong. (Not a SchoolParams: the shrunk distance may lie below its range.)"""
    gain = 1.0 + p.threat_cohesion * threat
    fields = dict(p.to_dict())
    fields.update(optimal_distance=p.optimal_distance * (1.0 - p.threat_compaction * threat),
                  attraction=p.attraction * gain, centring=p.centring * gain, anchoring=p.anchoring * gain)
    return _Params(fields)


# --- locomotion (cpp/motion.h) --------------------------------------------------------------

def tail_beat_frequency(speed, lengths, sw, p):
    return np.clip(speed / (sw * lengths), p.min_tail_beat_frequency, p.max_tail_beat_frequency)


def left_of(h):
    left = np.stack([-h[:, 1], h[:, 0], np.zeros(len(h))], axis=1)
    n = np.linalg.norm(left, axis=1, keepdims=True)
    return np.where(n > 1e-6, left / np.where(n > 0, n, 1), np.array([0.0, 1.0, 0.0]))


def wander_turn(wander_rate, noise, dt, p):
    """The random turn (rad/s, left and up; a third of it upward) over one step: its rate at the
    step's end and its mean over the step. An Ornstein-Uhlenbeck rate of correlation time
    tau = wander_time and stationary deviation s = wander / sqrt(2 tau), and the turn, its
    integral, drawn exactly from their joint normal law given the rate at the start (the
    moments written out as in Gillespie 1996, in the plain exp form); white noise,
    wander n / sqrt(dt) for both, at wander_time 0. noise: (N, 4) standard normals, the rate's
    pair and the mean's own pair."""
    scale = np.array([1.0, 1.0 / 3.0])
    n1, n2 = noise[:, :2] * scale, noise[:, 2:] * scale
    if p.wander_time <= 0:
        white = p.wander / np.sqrt(dt) * n1
        return white, white
    tau, s = p.wander_time, p.wander / np.sqrt(2 * p.wander_time)
    a = np.exp(-dt / tau)
    end_sd = s * np.sqrt(1 - a**2)
    mean_variance = (s * tau / dt) ** 2 * (2 * dt / tau - 3 + 4 * a - a**2)
    coupled = s**2 * tau * (1 - a) ** 2 / dt / end_sd  # Cov(w1, mean) / sd(w1)
    own = np.sqrt(mean_variance - coupled**2)
    end = a * wander_rate + end_sd * n1
    mean = tau * (1 - a) / dt * wander_rate + coupled * n1 + own * n2
    return end, mean


def integrate(x, heading, speed, phase, yaw_rate, wander_rate, lengths, sw, steering, noise, dt, p,
              turning_round=None):
    """One substep for every fish; returns the new (x, heading, speed, phase, yaw_rate,
    wander_rate)."""
    along = (steering * heading).sum(axis=1)
    alpha = p.drag * p.cruise_speed * lengths
    unclamped = (speed + dt * (alpha + along)) / (1 + p.drag * dt)
    new_speed = np.clip(unclamped, p.min_speed * lengths, p.max_speed * lengths)
    # Braking below the slowest speed is unmet; it turns the fish instead.
    unmet = np.maximum(0.0, (p.min_speed * lengths - unclamped) * (1 + p.drag * dt) / dt)

    left = left_of(heading)
    up = np.cross(heading, left)
    turning_speed = np.maximum(new_speed, TURNING_SPEED_FLOOR * lengths)
    new_wander, turn = wander_turn(wander_rate, noise, dt, p)
    lateral = steering - along[:, None] * heading
    # ... by yawing, to the side the request leans to when the turn begins, kept for the rest of
    # it (turning_round: the side a fish already committed to, 0 if none).
    lean = (lateral * left).sum(axis=1)
    side = np.where(lean >= 0, 1.0, -1.0)
    if turning_round is not None:
        side = np.where(turning_round != 0, turning_round, side)
    lateral = lateral + (side * unmet)[:, None] * left
    normal = lateral + turning_speed[:, None] * (turn[:, :1] * left + turn[:, 1:] * up)
    nm = np.linalg.norm(normal, axis=1)
    max_rate = np.minimum(p.max_turn_rate, turning_speed / (p.min_turn_radius * lengths))
    turn = np.minimum(nm / turning_speed, max_rate) * dt
    unit_normal = np.divide(normal, nm[:, None], out=np.zeros_like(normal), where=nm[:, None] > 0)
    h = np.cos(turn)[:, None] * heading + np.sin(turn)[:, None] * unit_normal
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    # Pitch limit, keeping the compass direction.
    s = np.sin(p.max_pitch)
    steep = np.abs(h[:, 2]) > s
    horizontal = np.linalg.norm(h[:, :2], axis=1)
    scale = np.sqrt(1 - s * s) / np.where(horizontal > 0, horizontal, 1)
    h = np.where(steep[:, None], np.stack([h[:, 0] * scale, h[:, 1] * scale, np.sign(h[:, 2]) * s], axis=1), h)
    h /= np.linalg.norm(h, axis=1, keepdims=True)

    yaw = np.arctan2(heading[:, 0] * h[:, 1] - heading[:, 1] * h[:, 0], heading[:, 0] * h[:, 0] + heading[:, 1] * h[:, 1]) / dt
    smoothing = 1 - np.exp(-dt / p.turn_smoothing) if p.turn_smoothing > 0 else 1.0
    new_yaw = yaw_rate + smoothing * (yaw - yaw_rate)
    new_x = x + (dt * new_speed)[:, None] * h
    ph = phase + TWO_PI * tail_beat_frequency(new_speed, lengths, sw, p) * dt
    return new_x, h, new_speed, np.mod(ph, TWO_PI), new_yaw, new_wander


def wander_noise(seed, count, substep):
    """(N, 4): each fish's two Box-Muller pairs of the substep, from counters 4 substep and
    4 substep + 2 of its stream."""
    return np.array([random_box_muller_normals(seed, 8 * i + 1, 4 * substep)
                     + random_box_muller_normals(seed, 8 * i + 1, 4 * substep + 2) for i in range(count)])


def step(x, heading, speed, phase, yaw_rate, wander_rate, lengths, sw, p, dt, substep, turning_round=None):
    """One substep of the whole school: steering, allocation, locomotion."""
    collision, boundary, alignment, schooling, _ = steering_requests(x, heading, speed, lengths, p)
    steer = allocate([boundary, collision, alignment, schooling], p.max_acceleration * lengths)
    noise = wander_noise(p.seed, len(x), substep) if p.wander > 0 else np.zeros((len(x), 4))
    new_x, new_heading, *rest = integrate(x, heading, speed, phase, yaw_rate, wander_rate, lengths, sw, steer,
                                          noise, dt, p, turning_round)
    # The separation moves each fish sideways only: its part across the new heading.
    move = separation(x, heading, lengths, p)
    move -= (move * new_heading).sum(axis=1, keepdims=True) * new_heading
    return (new_x + move, new_heading, *rest)


# --- the body frame and the wave (cpp/motion.cpp, cpp/swim_wave.cpp) ---------------------------

def orientation(heading, yaw_rate, p):
    """Quaternions w, x, y, z of the frame (forward, left, up), banked into the turn."""
    forward = heading
    left = left_of(heading)
    up = np.cross(forward, left)
    bank = np.clip(-p.bank_gain * yaw_rate, -p.max_bank, p.max_bank)
    c, s = np.cos(bank), np.sin(bank)
    # Roll about the forward axis: left' = c left + s up, up' = -s left + c up.
    left2 = c[:, None] * left + s[:, None] * up
    up2 = -s[:, None] * left + c[:, None] * up
    m = np.stack([forward, left2, up2], axis=2)  # columns
    return matrix_to_quaternion(m)


def matrix_to_quaternion(m):
    w = np.sqrt(np.maximum(0, 1 + m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2])) / 2
    x = np.sqrt(np.maximum(0, 1 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2])) / 2
    y = np.sqrt(np.maximum(0, 1 - m[:, 0, 0] + m[:, 1, 1] - m[:, 2, 2])) / 2
    z = np.sqrt(np.maximum(0, 1 - m[:, 0, 0] - m[:, 1, 1] + m[:, 2, 2])) / 2
    x = np.copysign(x, m[:, 2, 1] - m[:, 1, 2])
    y = np.copysign(y, m[:, 0, 2] - m[:, 2, 0])
    z = np.copysign(z, m[:, 1, 0] - m[:, 0, 1])
    return np.stack([w, x, y, z], axis=1)


def quaternion_rotate(q, v):
    """Rotates vectors v (N, 3) by unit quaternions q (N, 4, w x y z)."""
    w, u = q[:, :1], q[:, 1:]
    t = 2 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def envelope(x):
    """Videler & Hess (1984) mackerel midline half-amplitude, body lengths."""
    return 0.02 - 0.0825 * x + 0.1625 * x**2


def tail_tip_lateral(angles, fractions):
    """Forward kinematics (docs/conventions.md): the tail tip's +Y, body lengths."""
    psi = np.pi + np.cumsum(angles, axis=-1)
    return (fractions * np.sin(psi)).sum(axis=-1)


def wave_shape(fractions, tail_amplitude, wavelength):
    """A_k, d_k by the phasor derivation in swim_wave.cpp, then calibrated by bisection."""
    joints = np.concatenate([[0.0], np.cumsum(fractions)])
    k = TWO_PI / wavelength
    y = envelope(joints) * np.exp(-1j * k * joints)
    # Pin the snout to the axis by the rigid motion closest to the published midline.
    y = y - y[0] - joints * (-y[0] * joints.sum() / (joints**2).sum())
    slope = np.diff(y) / fractions
    joint = -(slope - np.concatenate([[0.0], slope[:-1]]))
    amplitude, delay = np.abs(joint), -np.angle(joint)

    def swing(scale):
        phi = np.linspace(0, TWO_PI, 2048, endpoint=False)[:, None]
        tip = tail_tip_lateral(scale * amplitude * np.sin(phi - delay), fractions)
        return tip.max() - tip.min()

    lo, hi = 0.0, 10.0
    for _ in range(80):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if swing(mid) < tail_amplitude else (lo, mid)
    return lo * amplitude, delay


def bone_angles(phase, speed, yaw_rate, lengths, amplitude, delay, fractions, p):
    scale = np.minimum(1.0, 0.5 + 0.5 * speed / (p.cruise_speed * lengths))
    wave = scale[:, None] * amplitude * np.sin(phase[:, None] - delay)
    arc = 0.5 * (fractions + np.concatenate([[0.0], fractions[:-1]]))
    curvature = yaw_rate / np.maximum(speed, TURNING_SPEED_FLOOR * lengths)
    gain = -p.turn_bend * curvature * lengths
    cap = p.max_bend / arc.sum()
    gain = np.clip(gain, -cap, cap)
    return wave + gain[:, None] * arc
