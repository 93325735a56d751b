// The neighbour kernel, written once against the SIMD pack interface and compiled once per
// path: include a path's packs first (kernels_baseline.cpp, kernels_avx2.cpp,
// kernels_avx512.cpp). Everything has internal linkage.
//
// Per fish, three stages:
//   A. Candidates: the grid rows round the fish (grid_view.h), eight at a time; those within
//      the perception radius are left-packed into a list, in row order.
//   B. The list, eight at a time in eight lanes (list position p in lane p % 8): the nearest
//      neighbour, the visible neighbours' heading and spring sums, and a cheap test of
//      whether the two body axes can be within personal space at all.
//   C. The pairs that pass that test, gathered over a group of fish: the closest points
//      between the two body axes (regularised where nearly parallel), eight pairs at a time,
//      now and kLookAhead on; then the pushes, eight at a time, each added to its fish's sum in
//      list order.
// Determinism: every step is the same IEEE operation per lane on either path; lane sums are
// combined in a fixed tree at the end; the personal-space pushes are summed one by one in list
// order, fish by fish; the list order is the grid's, which depends on the positions and the
// order the fish are stored in, never on the threads.
#pragma once

#include <cstddef>
#include <cstdint>

#include "grid_view.h"
#include "neighbour_kernel.h"
#include "swim_wave.h"  // kSnoutOffset

namespace shoal {
namespace {

constexpr int kLanes = 8;
// Sensed neighbours processed per batch (a multiple of kLanes). A fish with more, in a very
// crowded school, is done in several batches with the same lane sums, so the result does not
// depend on the batch size.
constexpr int kBatch = 256;
// Contact candidates held before stage C runs over them, and the fish whose candidates are
// gathered into one run of stage C (more pairs at once: the divisions of different pairs
// overlap).
constexpr int kContactCapacity = 2 * kBatch;
constexpr int kGroup = 32;
// How far ahead (s) a fish anticipates a neighbour's approach: about a reaction time.
constexpr float kLookAhead = 0.25f;

inline F8 clamp01(F8 v) {
  const F8 zero = splat(0.0f), one = splat(1.0f);
  return select(v < zero, zero, select(one < v, one, v));
}

// The fish doing the sensing.
struct Self {
  float p[3];
  float h[3];
  float length, speed;
  float radius2;   // m^2, perception radius squared
  float optimal;   // m
  float personal;  // m, collision distance
  float cos_half_view;
  int slot;  // its own
};

// Fish `fish`'s sum `field` in the kernel's output (neighbour_kernel.h).
inline float& sum_at(float* out, int field, int fish) { return out[field * kSenseStride + fish]; }

// Running sums of stage B, lane by lane.
struct LaneSums {
  F8 heading[3];
  F8 spring[3];
  F8 nearest_d2;
  F8 nearest_record;  // its record offset (kRecordShift), as int bits (load_bits)
  int visible = 0;
};

// Contact candidates (stage B -> C) of a group of fish, struct of arrays: r, the neighbour's
// heading, length and speed, and the fish's own heading, length, collision distance and speed
// (the same in every lane of a pack, stored as they are, not packed); with room for one pack
// of eight more.
enum { kCx, kCy, kCz, kChx, kChy, kChz, kCl, kCsj, kCix, kCiy, kCiz, kCli, kCpersonal, kCsi, kCFields };
// Filled in by stage C from those: r kLookAhead on, and |r|.
enum { kClx = kCFields, kCly, kClz, kCd, kCRows };
// Stage C's results: the gap vector now and kLookAhead on, and where along fish i's axis the
// contact is now (kSnoutOffset - s).
enum { kGx, kGy, kGz, kGlx, kGly, kGlz, kGahead, kGFields };
constexpr int kRow = kContactCapacity + kLanes;  // floats from one field's row to the next
struct Contacts {
  int n = 0;
  alignas(32) int owner[kRow];  // index into the output
  alignas(32) float c[kCRows][kRow];
  alignas(32) float gap[kGFields][kRow];
};

// A call's fish's sums, fish by fish as 8-float records (kPushFloats), written into the
// output's rows at the end of the call eight fish at a time (write_records).
// - Stage C's pushes (kPushX ..., kMoveX ...): a pair's six terms are added to its fish's record
//   as one pack, not one by one into the six rows of the output. (Per pair that was six loads,
//   adds and stores, 22 % of stage C's instructions.) Each field is still summed pair by pair in
//   list order, the same bits.
// - Stage B's lane sums (the visible neighbours' heading sum, x, y, z, then their spring sum): a
//   fish's lanes summed all at once (lane_sums).
enum { kPushX, kPushY, kPushZ, kMoveX, kMoveY, kMoveZ, kPushFloats = 8 };
struct FishRecords {
  alignas(32) float fish[kSenseStride][kPushFloats];
};
// Eight records in a row, as gather_records and scatter_records take them: their byte offsets.
constexpr int kFishRecordBytes = kPushFloats * int(sizeof(float));
constexpr int kEightFishRecords[kLanes] = {0 * kFishRecordBytes, 1 * kFishRecordBytes, 2 * kFishRecordBytes,
                                           3 * kFishRecordBytes, 4 * kFishRecordBytes, 5 * kFishRecordBytes,
                                           6 * kFishRecordBytes, 7 * kFishRecordBytes};

// The list of sensed neighbours (stage A -> B), with room for a whole batch plus one pack.
struct Scratch {
  alignas(32) int j[kBatch + kLanes];  // sensed neighbours' record offsets (kRecordShift)
  Contacts contacts;
  FishRecords pushes;  // stage C's
  FishRecords totals;  // stage B's lane sums
};

// Closest approach between the two fish's straight body axes, each from the snout (kSnoutOffset
// l ahead of the reference point) to the tail tip; Ericson, Real-Time Collision Detection
// (2005), 5.1.9: the closest points of the two infinite lines, clamped to the segments in turn,
// with the infinite lines' problem regularised where the axes are nearly parallel (below).
//
// Fish i's axis is p1 + s d1 (from its reference point), fish j's r + p2 + t d2, s and t in [0, 1];
// w = p1 - p2 - r, a = d1 . d1, e = d2 . d2, b = d1 . d2, c = d1 . w, f = d2 . w. The lines'
// closest points minimise |w + s d1 - t d2|^2: setting both derivatives to zero gives
// t = (b s + f) / e and s = (b f - c e) / (a e - b^2). For parallel axes a e - b^2 = 0 and every
// point of the overlap is as close; for nearly parallel ones s is ill-conditioned: a rounding
// of the inputs' directions of epsilon moves it by about epsilon |w| / (l_i sin^2 theta), theta
// the angle between the axes, so in single precision the closest point wandered along the axis
// with rounding within a degree of parallel, and a threshold that took such axes as parallel
// made it jump to the snout (bench/README.md, "Inside the kernels again"). So the lines'
// problem is regularised toward fish i's snout, as Tikhonov regularisation does: minimise
// |w + s d1 - t d2|^2 + kParallelPull a s^2. Its derivatives give the same t and
// s = (b f - c e) / ((1 + kParallelPull) a e - b^2), whose denominator is at least
// kParallelPull a e: rounding moves s by at most about 10 epsilon |w| / (kParallelPull l_i),
// 0.006 for axes a length apart, and nowhere a threshold. The lines' s becomes s sin^2 theta /
// (sin^2 theta + kParallelPull): three quarters of it at 1 degree from parallel, 0.96 at 3;
// nearly parallel axes, whose gap hardly changes along the overlap, get the point of it nearest
// fish i's snout, as exactly parallel ones always did (s = 0), and the closest point is now
// continuous as the axes turn through parallel. The gap found is at most about
// sqrt(kParallelPull) / 2 l (0.005 l) longer than the least, where theta is about
// sqrt(kParallelPull) (tests/test_reference_model.py checks both against exact oracles).
constexpr float kParallelPull = 1e-4f;
// What depends on the headings and lengths alone (AxisPair) is shared by the two positions
// tried, now and kLookAhead on, the reciprocals of a, e and the denominator too: the divider is
// what bounds this loop, and 1 / a and 1 / e come from one division, e / (a e) and a / (a e).
struct AxisPair {
  F8 p1[3], d1[3];  // fish i's snout and axis, from its reference point
  F8 p2[3], d2[3];  // fish j's, from its own
  F8 a, e, b;
  F8 inv_a, inv_e, inv_denom;
};
inline AxisPair axis_pair(const F8 hi[3], F8 li, const F8 hj[3], F8 lj) {
  const F8 snout = splat(float(kSnoutOffset));
  const F8 ki = snout * li, kj = snout * lj, mli = -li, mlj = -lj;
  AxisPair q;
  for (int k = 0; k < 3; ++k) {
    q.p1[k] = ki * hi[k];
    q.d1[k] = mli * hi[k];
    q.p2[k] = kj * hj[k];
    q.d2[k] = mlj * hj[k];
  }
  q.a = li * li;
  q.e = lj * lj;
  q.b = (q.d1[0] * q.d2[0] + q.d1[1] * q.d2[1]) + q.d1[2] * q.d2[2];
  const F8 ae = q.a * q.e;
  const F8 inv_ae = splat(1.0f) / ae;
  q.inv_a = q.e * inv_ae;
  q.inv_e = q.a * inv_ae;
  q.inv_denom = splat(1.0f) / ((ae + splat(kParallelPull) * ae) - q.b * q.b);
  return q;
}
// r = x_j - x_i. Returns the vector from fish i's closest point to fish j's, and s, how far
// along fish i's axis (0 snout, 1 tail tip) its closest point lies.
struct AxisGap {
  F8 x, y, z, s;
};
inline AxisGap axis_gap(const AxisPair& q, F8 rx, F8 ry, F8 rz) {
  const F8 zero = splat(0.0f), one = splat(1.0f);
  const F8 p2x = rx + q.p2[0], p2y = ry + q.p2[1], p2z = rz + q.p2[2];
  const F8 wx = q.p1[0] - p2x, wy = q.p1[1] - p2y, wz = q.p1[2] - p2z;
  const F8 c = (q.d1[0] * wx + q.d1[1] * wy) + q.d1[2] * wz;
  const F8 f = (q.d2[0] * wx + q.d2[1] * wy) + q.d2[2] * wz;
  // s for t clamped to either end, -c / a at t = 0 and (b - c) / a at t = 1, taken before t is
  // known: beside the chain of two divisions that finds t, not after it.
  const F8 s_at_0 = clamp01(-c * q.inv_a), s_at_1 = clamp01((q.b - c) * q.inv_a);
  F8 s = clamp01((q.b * f - c * q.e) * q.inv_denom);
  F8 t = (q.b * s + f) * q.inv_e;
  const M8 below = t < zero;
  const M8 above = and_not(t > one, below);
  s = select(below, s_at_0, select(above, s_at_1, s));
  t = select(below, zero, select(above, one, t));
  return {(p2x + t * q.d2[0]) - (q.p1[0] + s * q.d1[0]), (p2y + t * q.d2[1]) - (q.p1[1] + s * q.d1[1]),
          (p2z + t * q.d2[2]) - (q.p1[2] + s * q.d1[2]), s};
}

// How far a fish's body reaches from its axis along the unit vector a, per unit of its length:
// an upright ellipse of half-width w and half-height h (body_width / 2, body_depth / 2), whose
// support function is sqrt(w^2 (a . side)^2 + h^2 (a . up)^2). Its up is the world's z made
// square to the heading: z - h_z h, of squared length 1 - h_z^2, so a . up = (a_z - h_z (a . h))
// / sqrt(1 - h_z^2). For a square to the heading (a . side)^2 = 1 - (a . up)^2, which leaves
// sqrt(w^2 + (h^2 - w^2) (a . up)^2). Where a closest point is an end of an axis, a need not be
// square to it; (a . up)^2 is then kept to at most 1. A fish swimming straight up or down has
// no up: it is taken as deep all round.
inline F8 body_reach(F8 ax, F8 ay, F8 az, F8 hx, F8 hy, F8 hz, float w, float h) {
  const F8 one = splat(1.0f);
  const F8 level = one - hz * hz;
  const F8 rise = az - hz * ((ax * hx + ay * hy) + az * hz);
  const F8 up2 = select(level > splat(1e-6f), min(rise * rise / level, one), one);
  return sqrt(splat(w * w) + splat(h * h - w * w) * up2);
}

// Stage C over the candidates gathered: closest points, then the pushes, eight at a time, each
// added to its fish's sums in list order. Empties the buffer.
inline void contacts(Contacts& k, const NeighbourData& data, FishRecords& sums) {
  const int n = k.n;
  if (n == 0) return;
  const int padded = (n + kLanes - 1) / kLanes * kLanes;
  for (int q = n; q < padded; ++q) {  // pad with a real pair; its push is not added
    for (int field = 0; field < kCFields; ++field) k.c[field][q] = k.c[field][0];
  }
  // Where fish j is kLookAhead on relative to fish i, if both keep their velocities, and how
  // far it is now (the d stage B found, to the bit), for the candidates alone: stage B's
  // pre-test needs only the projections of that motion.
  const F8 look = splat(kLookAhead);
  for (int q = 0; q < padded; q += kLanes) {
    const F8 dx = load(k.c[kCx] + q), dy = load(k.c[kCy] + q), dz = load(k.c[kCz] + q);
    const F8 sj = load(k.c[kCsj] + q), si = load(k.c[kCsi] + q);
    store(k.c[kClx] + q, dx + look * (sj * load(k.c[kChx] + q) - si * load(k.c[kCix] + q)));
    store(k.c[kCly] + q, dy + look * (sj * load(k.c[kChy] + q) - si * load(k.c[kCiy] + q)));
    store(k.c[kClz] + q, dz + look * (sj * load(k.c[kChz] + q) - si * load(k.c[kCiz] + q)));
    store(k.c[kCd] + q, sqrt((dx * dx + dy * dy) + dz * dz));
  }
  const F8 snout = splat(float(kSnoutOffset));
  for (int q = 0; q < padded; q += kLanes) {
    const F8 hi[3] = {load(k.c[kCix] + q), load(k.c[kCiy] + q), load(k.c[kCiz] + q)};
    const F8 hj[3] = {load(k.c[kChx] + q), load(k.c[kChy] + q), load(k.c[kChz] + q)};
    const AxisPair pair = axis_pair(hi, load(k.c[kCli] + q), hj, load(k.c[kCl] + q));
    const AxisGap now = axis_gap(pair, load(k.c[kCx] + q), load(k.c[kCy] + q), load(k.c[kCz] + q));
    const AxisGap later = axis_gap(pair, load(k.c[kClx] + q), load(k.c[kCly] + q), load(k.c[kClz] + q));
    store(k.gap[kGx] + q, now.x);
    store(k.gap[kGy] + q, now.y);
    store(k.gap[kGz] + q, now.z);
    store(k.gap[kGlx] + q, later.x);
    store(k.gap[kGly] + q, later.y);
    store(k.gap[kGlz] + q, later.z);
    store(k.gap[kGahead] + q, snout - now.s);
  }
  // Personal space: bodies are rods, so it is measured between the two body axes. Inside
  // collision_distance the push away grows linearly to 1 at contact. Where the bodies are
  // closest now sets the push's direction and where it acts; how deep it is uses the smaller of
  // the gap now and kLookAhead seconds on, if both keep their velocities: a fish reacts to a
  // neighbour closing in before it arrives. (Taking the minimum keeps the push continuous in
  // the state, which a switch between the two would not.)
  const F8 one = splat(1.0f), zero = splat(0.0f);
  const float half_width = data.body_half_width, half_height = data.body_half_height;
  const float widest = half_width > half_height ? half_width : half_height;
  // The pack's pairs' terms, pair by pair: records of kPushFloats, the last two zero.
  alignas(32) float add[kLanes][kPushFloats];
  for (int q = 0; q < padded; q += kLanes) {
    const F8 personal = load(k.c[kCpersonal] + q);
    const F8 hx = load(k.c[kCix] + q), hy = load(k.c[kCiy] + q), hz = load(k.c[kCiz] + q);
    const F8 gx = load(k.gap[kGx] + q), gy = load(k.gap[kGy] + q), gz = load(k.gap[kGz] + q);
    const F8 lx = load(k.gap[kGlx] + q), ly = load(k.gap[kGly] + q), lz = load(k.gap[kGlz] + q);
    const F8 g_now = sqrt((gx * gx + gy * gy) + gz * gz);
    const F8 g = min(g_now, sqrt((lx * lx + ly * ly) + lz * lz));
    // Axes that touch exactly have no gap direction; push along the centres' line instead.
    const M8 apart = g_now > splat(1e-6f) * personal;
    // (The operands chosen before dividing, and one reciprocal for the three.)
    const F8 inv_length = one / select(apart, g_now, load(k.c[kCd] + q));
    const F8 ax = select(apart, gx, load(k.c[kCx] + q)) * inv_length;
    const F8 ay = select(apart, gy, load(k.c[kCy] + q)) * inv_length;
    const F8 az = select(apart, gz, load(k.c[kCz] + q)) * inv_length;
    const F8 depth = one - g / personal;
    const F8 push_x = -ax * depth, push_y = -ay * depth, push_z = -az * depth;
    // A fish turns about its reference point, so turning away from a contact behind that
    // point would swing its tail into the neighbour. The push across the body fades out as the
    // contact moves from 0.1 L ahead of the reference point to 0.1 L behind it, leaving the
    // part along the body (speed up, slow down); the neighbour, whose front is the part in
    // contact, does the turning.
    const F8 along_push = (push_x * hx + push_y * hy) + push_z * hz;
    const F8 w = (load(k.gap[kGahead] + q) + splat(0.1f)) * splat(5.0f);  // over 0.2
    const F8 across_weight = select(w < zero, zero, select(one < w, one, w));
    // Outside personal space nothing is added: +0 added to a sum that starts at +0 changes
    // no bit.
    const M8 inside = g < personal;
    F8 terms[kPushFloats];
    terms[kPushX] = keep(inside, along_push * hx + across_weight * (push_x - along_push * hx));
    terms[kPushY] = keep(inside, along_push * hy + across_weight * (push_y - along_push * hy));
    terms[kPushZ] = keep(inside, along_push * hz + across_weight * (push_z - along_push * hz));
    // Bodies closer than the least clearance now are moved apart, each fish by half the
    // shortfall, straight away from the other (position-based dynamics, Mueller et al. 2007, one
    // Jacobi step: each fish's move is from the positions at the substep's start, so the order
    // the fish are taken in does not matter). The clearance is at most the collision distance,
    // so every such pair is a candidate. A body reaches the larger of its half-width and
    // half-height at most: where no pair of the pack is closer than two such and the room (by a
    // margin far above rounding), none is short of its clearance, which is most packs.
    const F8 li = load(k.c[kCli] + q), lj = load(k.c[kCl] + q);
    const F8 room = splat(kClearanceRoom) * li;
    F8 shortfall = zero;
    if (bits(g_now < splat(1.0001f * widest) * (li + lj) + room) != 0) {
      const F8 jx = load(k.c[kChx] + q), jy = load(k.c[kChy] + q), jz = load(k.c[kChz] + q);
      const F8 clearance =
          min(body_reach(ax, ay, az, hx, hy, hz, half_width, half_height) * li +
                  body_reach(ax, ay, az, jx, jy, jz, half_width, half_height) * lj + room,
              personal);
      shortfall = keep(g_now < clearance, splat(0.5f) * (clearance - g_now));
    }
    terms[kMoveX] = -ax * shortfall;
    terms[kMoveY] = -ay * shortfall;
    terms[kMoveZ] = -az * shortfall;
    terms[6] = terms[7] = zero;
    scatter_records(reinterpret_cast<char*>(&add[0][0]), kEightFishRecords, terms);
    const int lanes = n - q < kLanes ? n - q : kLanes;
    for (int l = 0; l < lanes; ++l) {
      float* const fish = sums.fish[k.owner[q + l]];
      store(fish, load(fish) + load(add[l]));
    }
  }
  k.n = 0;
}

// Records of the call's fish [0, count), their first six fields, into the output's rows
// (neighbour_kernel.h) `row[0, 6)`: eight fish at a time through a transpose, the rest one by one.
inline void write_records(const float (*records)[kPushFloats], int count, const int row[6], float* out) {
  int w = 0;
  for (; w + kLanes <= count; w += kLanes) {
    F8 field[kPushFloats];
    gather_records(reinterpret_cast<const char*>(records[w]), kEightFishRecords, field);
    for (int a = 0; a < 6; ++a) store(&sum_at(out, row[a], w), field[a]);
  }
  for (; w < count; ++w) {
    for (int a = 0; a < 6; ++a) sum_at(out, row[a], w) = records[w][a];
  }
}

// Stage B over list entries [0, n).
inline void sensed_batch(const NeighbourData& data, const Self& f, Scratch& b, int n, LaneSums& sums, int owner) {
  Contacts& k = b.contacts;
  if (k.n + n + kLanes > kContactCapacity) contacts(k, data, b.pushes);  // room for every entry
  const F8 zero = splat(0.0f);
  const F8 px = splat(f.p[0]), py = splat(f.p[1]), pz = splat(f.p[2]);
  const F8 hix = splat(f.h[0]), hiy = splat(f.h[1]), hiz = splat(f.h[2]);
  const F8 li = splat(f.length), si = splat(f.speed);
  const F8 optimal = splat(f.optimal), cos_half = splat(f.cos_half_view);
  const F8 personal = splat(f.personal);
  // How far fish j's axis reaches toward fish i along a unit axis u per unit of h_j . u, from
  // behind and from ahead.
  const F8 tail_share = splat(float(1.0 - kSnoutOffset)), snout_share = splat(float(-kSnoutOffset));
  const F8 look = splat(kLookAhead), relative = splat(1e-4f);
  // The contact pre-test's: how far fish i swims in kLookAhead (m), and its share of the
  // threshold, the collision distance and the margin's terms of its own.
  const F8 reach_i = look * si;
  const F8 margin_i = personal + relative * (li + reach_i);
  // Held here, not read through k and data in each pack: the stores below may alias them.
  const char* const records = reinterpret_cast<const char*>(data.record);
  const bool exhaustive = data.exhaustive_contacts;
  int count = k.n;  // candidates
  for (int p = 0; p < n; p += kLanes) {
    const M8 valid = lanes_below(n - p);
    const int* j = b.j + p;
    F8 rec[kRecordFloats];
    gather_records(records, j, rec);
    // r and d2 again, the same operations as in stage A: the same bits.
    const F8 dx = rec[kRecordX] - px, dy = rec[kRecordY] - py, dz = rec[kRecordZ] - pz;
    const F8 d2 = (dx * dx + dy * dy) + dz * dz;
    const F8 d = sqrt(d2);
    const F8 hjx = rec[kRecordHx], hjy = rec[kRecordHy], hjz = rec[kRecordHz];

    // Nearest neighbour in every direction: the first at the smallest distance.
    const M8 closer = valid & (d2 < sums.nearest_d2);
    sums.nearest_d2 = select(closer, d2, sums.nearest_d2);
    sums.nearest_record = select(closer, load_bits(j), sums.nearest_record);

    // The eyes see all but a blind sector behind; the lateral line (personal space) senses
    // all round.
    const F8 along = (dx * hix + dy * hiy) + dz * hiz;
    const M8 visible = valid & (along >= d * cos_half);
    sums.visible += __builtin_popcount(bits(visible));
    sums.heading[0] = sums.heading[0] + keep(visible, hjx);
    sums.heading[1] = sums.heading[1] + keep(visible, hjy);
    sums.heading[2] = sums.heading[2] + keep(visible, hjz);
    // f(r) = (|r| - D) r / |r|, with one division instead of one per axis.
    const F8 stretch = (d - optimal) / d;
    sums.spring[0] = sums.spring[0] + keep(visible, stretch * dx);
    sums.spring[1] = sums.spring[1] + keep(visible, stretch * dy);
    sums.spring[2] = sums.spring[2] + keep(visible, stretch * dz);

    // Can the axes be within personal space, now or kLookAhead on? Projected on any unit
    // axis u, two segments are at least as far apart as their projections (separating axis).
    // The axis tried is across fish i's heading toward j (fish side by side), u = q / |q| with
    // q = r - (h_i . r) h_i: fish i's axis projects to a point (h_i . u = 0), fish j's spans
    // lj [kSnoutOffset - 1, kSnoutOffset] (h_j . u) about its reference point, and the centres
    // are |q| apart now, or (q + closing) . u later. A pair whose gap is sure to be at least the
    // collision distance, by a margin far above float rounding, is skipped: the closest-point
    // test would find no push (this changes nothing in the results). The test is taken times
    // |q|, which is positive, and squared, sep_q > threshold |q| as sep_q > 0 and sep_q^2 >
    // threshold^2 |q|^2, so it needs no division and no square root: off the chain of latencies
    // that ends in the pack below. The closing velocity's projection comes from the dot products
    // taken: with c = kLookAhead (s_j h_j - s_i h_i), c . r = kLookAhead (s_j (h_j . r) - s_i
    // (h_i . r)), and since q = r - (h_i . r) h_i, h_j . q = h_j . r - (h_i . r)(h_i . h_j) and
    // c . q = c . r - (h_i . r) kLookAhead (s_j (h_i . h_j) - s_i). Each is off from the direct
    // sum by a few roundings of terms up to d or kLookAhead (s_i + s_j) d, well inside the
    // margin, which is 1e-4 d times |q|, and |q| is at least the collision distance where the
    // test can pass. (|q|^2 is summed from q itself: d^2 - (h_i . r)^2 would cancel for a fish
    // far ahead in line.) A second axis, along r, parted fish in line ahead or behind, which
    // this one cannot: 4.4 candidates a fish of 10,000 against 4.85 without it, but its terms
    // cost stage B more than stage C's extra pairs (bench/README.md, "Stage C in float").
    const F8 lj = rec[kRecordLength], sj = rec[kRecordSpeed];
    M8 candidate = valid;
    if (!exhaustive) {
      const F8 aj = (hjx * dx + hjy * dy) + hjz * dz;     // h_j . r
      const F8 hh = (hjx * hix + hjy * hiy) + hjz * hiz;  // h_i . h_j
      const F8 reach_j = look * sj;  // m, how far fish j swims in kLookAhead
      const F8 closing_r = reach_j * aj - reach_i * along;  // c . r
      const F8 qx = dx - along * hix, qy = dy - along * hiy, qz = dz - along * hiz;
      const F8 q2 = (qx * qx + qy * qy) + qz * qz;
      const F8 bj = aj - along * hh;
      const F8 extent_q = lj * max(tail_share * bj, snout_share * bj);
      const F8 closing_q = closing_r - along * (reach_j * hh - reach_i);
      const F8 separation_q = (q2 + min(closing_q, zero)) - extent_q;  // times |q|
      const F8 threshold = margin_i + relative * ((d + lj) + reach_j);
      const M8 apart_q = (separation_q > zero) & (separation_q * separation_q > (threshold * threshold) * q2);
      candidate = and_not(valid, apart_q);
    }
    const int mask = bits(candidate);
    const auto pack = pack_permutation(mask);
    // One base and fixed offsets: the fields are rows of one array.
    float* const c = &k.c[0][0] + count;
    pack_store(c + kCx * kRow, dx, pack);
    pack_store(c + kCy * kRow, dy, pack);
    pack_store(c + kCz * kRow, dz, pack);
    pack_store(c + kChx * kRow, hjx, pack);
    pack_store(c + kChy * kRow, hjy, pack);
    pack_store(c + kChz * kRow, hjz, pack);
    pack_store(c + kCl * kRow, lj, pack);
    pack_store(c + kCsj * kRow, sj, pack);
    count += __builtin_popcount(mask);
  }
  // Fish i's own fields and its index, the same for all its candidates: once a call, not a pack
  // (at least once, whether or not there are any: no branch to mispredict in most calls).
  int q = k.n;
  do {
    float* const c = &k.c[0][0] + q;
    store(c + kCix * kRow, hix);
    store(c + kCiy * kRow, hiy);
    store(c + kCiz * kRow, hiz);
    store(c + kCli * kRow, li);
    store(c + kCpersonal * kRow, personal);
    store(c + kCsi * kRow, si);
    fill_ints(k.owner + q, owner);
    q += kLanes;
  } while (q < count);
  k.n = count;
}

// Stage A's test, one pack: which lanes are within range and not at the fish's own place (which
// also skips the fish itself), as a lane mask.
// r = (dx, dy, dz); d^2 is computed as stage B computes it again: the same bits.
inline int within_range(F8 dx, F8 dy, F8 dz, F8 radius2) {
  const F8 d2 = (dx * dx + dy * dy) + dz * dz;
  return bits(and_not(d2 != splat(0.0f), d2 > radius2));
}
// The bits of the first `remaining` lanes (all eight from eight on).
inline int first_lanes(int remaining) {
  const unsigned left = unsigned(remaining) < unsigned(kLanes) ? unsigned(remaining) : unsigned(kLanes);
  return int((1u << left) - 1u);
}

// Stage A's batch is full: stage B over its whole packs of eight, the rest kept for the next.
inline void flush_whole_packs(const NeighbourData& data, const Self& f, Scratch& b, int* n, int* base,
                              LaneSums& sums, int owner) {
  const int done = *n / kLanes * kLanes;
  sensed_batch(data, f, b, done, sums, owner);
  for (int k = done; k < *n; ++k) b.j[k - done] = b.j[k];
  *base += done;
  *n -= done;
}

// Stage A over candidates [begin, end) (a grid run's or a list's): whole packs, then the last
// masked to the end, in pieces that fit in the batch whatever passes, so the inner loop makes
// no call. within(k) is the pack at k's lane mask, take(k, mask) packs those lanes into the
// batch, which holds *n entries; flush() makes room (flush_whole_packs).
template <class Within, class Take, class Flush>
inline void take_in_pieces(int begin, int end, const int* n, Within&& within, Take&& take, Flush&& flush) {
  for (int piece = begin; piece < end; piece += kBatch - kLanes) {
    const int stop = piece + (kBatch - kLanes) < end ? piece + (kBatch - kLanes) : end;
    if (*n + (stop - piece) > kBatch) flush();
    int k = piece;
    for (; k + kLanes <= stop; k += kLanes) take(k, within(k));
    if (k < stop) take(k, within(k) & first_lanes(stop - k));
  }
}

// Stage A for one fish: the candidates in the grid rows round it, within its perception
// radius, left-packed into the batch; full batches go through stage B as they fill.
inline void sense_one(const NeighbourData& data, const Self& f, Scratch& b, LaneSums& sums, int owner,
                      float* out) {
  const float* const xs = data.x;
  const float* const ys = data.y;
  const float* const zs = data.z;
  const float radius = data.perception_radius * f.length;
  const F8 px = splat(f.p[0]), py = splat(f.p[1]), pz = splat(f.p[2]);
  const F8 radius2 = splat(f.radius2);
  int n = 0;     // entries in the current batch
  int base = 0;  // list position of its first entry
  const auto within = [&](int j0) {
    return within_range(load(xs + j0) - px, load(ys + j0) - py, load(zs + j0) - pz, radius2);
  };
  const auto take = [&](int j0, int mask) {
    pack_store_index(b.j + n, j0, pack_permutation(mask), kRecordShift);
    n += __builtin_popcount(mask);
  };
  const auto flush = [&] { flush_whole_packs(data, f, b, &n, &base, sums, owner); };
  // The runs of the rows of cells that the cube round the fish meets (grid_view.h).
  grid_for_each_run(data.grid, f.p, radius,
                    [&](int run_begin, int run_end) { take_in_pieces(run_begin, run_end, &n, within, take, flush); });
  fill_ints(b.j + n, f.slot << kRecordShift);  // the last pack's lanes past the end: masked
  sensed_batch(data, f, b, n, sums, owner);
  sum_at(out, kSensed, owner) = float(base + n);
}

// Stage A from the fish's Verlet list instead of the grid: the entries within its perception
// radius, the same test as sense_one's, left-packed into the batch in list order.
inline void sense_from_list(const NeighbourData& data, const Self& f, Scratch& b, LaneSums& sums, int owner,
                            float* out) {
  const int slot = f.slot;
  const int* const list = data.lists.blocks[slot / kListBlock] + data.lists.begin[slot];
  const int size = data.lists.size[slot];
  const F8 px = splat(f.p[0]), py = splat(f.p[1]), pz = splat(f.p[2]);
  const F8 radius2 = splat(f.radius2);
  int n = 0;     // entries in the current batch
  int base = 0;  // list position of its first entry
  const auto within = [&](int k0) {
    F8 q[3];
    gather_positions(reinterpret_cast<const char*>(data.record), list + k0, q);
    return within_range(q[0] - px, q[1] - py, q[2] - pz, radius2);
  };
  const auto take = [&](int k0, int mask) {
    pack_store_ints(b.j + n, list + k0, pack_permutation(mask));
    n += __builtin_popcount(mask);
  };
  // The last pack's lanes past the list read the next entries of its block, or the block's
  // padding: real slots. A list is one piece but in a very crowded school.
  take_in_pieces(0, size, &n, within, take, [&] { flush_whole_packs(data, f, b, &n, &base, sums, owner); });
  fill_ints(b.j + n, f.slot << kRecordShift);  // the last pack's lanes past the end: masked
  sensed_batch(data, f, b, n, sums, owner);
  sum_at(out, kSensed, owner) = float(base + n);
}

// The slots j within radius + skin[j] (m) of slot `slot`'s position (all but those at distance
// zero), in the grid's row order, into out[0, capacity) as record offsets (j << kRecordShift);
// returns how many there are. The grid is scanned to radius + max_skin (max_skin >= skin[j] of
// every such j; skin readable kSnapshotPadding past the last slot). All were written if that count
// plus kLanes is at most `capacity`; if not, the caller makes room and asks again.
int list_neighbours_impl(const NeighbourData& data, int slot, float radius, const float* skin, float max_skin,
                         int* out, int capacity) {
  const float p[3] = {data.x[slot], data.y[slot], data.z[slot]};
  const F8 px = splat(p[0]), py = splat(p[1]), pz = splat(p[2]);
  const F8 own = splat(radius);
  int n = 0;
  const auto within = [&](int j0) {
    const F8 reach = own + load(skin + j0);
    return within_range(load(data.x + j0) - px, load(data.y + j0) - py, load(data.z + j0) - pz, reach * reach);
  };
  const auto take = [&](int j0, int mask) {
    if (n + kLanes <= capacity) pack_store_index(out + n, j0, pack_permutation(mask), kRecordShift);
    n += __builtin_popcount(mask);
  };
  // Each run in whole packs, then the last one masked to the run's end.
  grid_for_each_run(data.grid, p, radius + max_skin, [&](int begin, int end) {
    int j0 = begin;
    for (; j0 + kLanes <= end; j0 += kLanes) take(j0, within(j0));
    if (j0 < end) take(j0, within(j0) & first_lanes(end - j0));
  });
  return n;
}

// The sums for the fish in sorted slots [begin, end): each senses from its own slot.
void sense_neighbours_impl(const NeighbourData& data, int begin, int end, float* out) {
  Scratch b;
  b.contacts.n = 0;
  for (int s = begin; s < end; ++s) {
    Self f;
    f.slot = s;
    f.p[0] = data.x[s];
    f.p[1] = data.y[s];
    f.p[2] = data.z[s];
    const float* rec = data.record + std::size_t(kRecordFloats) * s;
    f.h[0] = rec[kRecordHx];
    f.h[1] = rec[kRecordHy];
    f.h[2] = rec[kRecordHz];
    f.length = rec[kRecordLength];
    f.speed = rec[kRecordSpeed];
    const float radius = data.perception_radius * f.length;
    f.radius2 = radius * radius;
    f.optimal = data.optimal_distance * f.length;
    f.personal = data.collision_distance * f.length;
    f.cos_half_view = data.cos_half_view;

    LaneSums sums;
    const F8 zero = splat(0.0f);
    for (int a = 0; a < 3; ++a) sums.heading[a] = sums.spring[a] = zero;
    sums.nearest_d2 = splat(__builtin_inff());
    sums.nearest_record = zero;
    const int w = s - begin;
    store(b.pushes.fish[w], zero);  // stage C adds, perhaps later
    if (data.lists.blocks != nullptr) {
      sense_from_list(data, f, b, sums, s - begin, out);
    } else {
      sense_one(data, f, b, sums, s - begin, out);
    }
    if ((s - begin) % kGroup == kGroup - 1) contacts(b.contacts, data, b.pushes);

    const F8 lanes[kLanes] = {sums.heading[0], sums.heading[1], sums.heading[2],
                              sums.spring[0], sums.spring[1], sums.spring[2], zero, zero};
    store(b.totals.fish[w], lane_sums(lanes));
    // The nearest: the smallest distance, and of the lanes at it the lowest slot. (Each lane
    // keeps the first of its own at its smallest distance, and a list runs up the slots, the
    // grid's rows in turn, except where a periodic grid wraps round: so this is the first in
    // list order, as a fresh scan would find it, wherever the grid does not wrap.) Its offset
    // is taken as stage B took it: the same bits.
    const float nearest_d2 = lane_min(sums.nearest_d2);
    const bool any = nearest_d2 < __builtin_inff();
    int at = ~bits(sums.nearest_d2 != splat(nearest_d2)) & ((1 << kLanes) - 1);  // lanes at it
    alignas(32) int offset[kLanes];  // record offsets, in the slots' order
    store_bits(offset, sums.nearest_record);
    int j = at != 0 ? offset[__builtin_ctz(at)] : 0;
    for (at &= at - 1; at != 0; at &= at - 1) {
      const int other = offset[__builtin_ctz(at)];
      j = other < j ? other : j;
    }
    sum_at(out, kNearestDistance2, w) = nearest_d2;
    const float* nearest = record_at(reinterpret_cast<const char*>(data.record), j);  // in cache since stage B
    for (int a = 0; a < 3; ++a) sum_at(out, kNearestX + a, w) = any ? nearest[kRecordX + a] - f.p[a] : 0.0f;
    sum_at(out, kVisible, w) = float(sums.visible);
  }
  contacts(b.contacts, data, b.pushes);
  static constexpr int kPushRows[6] = {kPersonalX, kPersonalY, kPersonalZ, kSeparationX, kSeparationY, kSeparationZ};
  static constexpr int kTotalRows[6] = {kHeadingSumX, kHeadingSumY, kHeadingSumZ, kSpringSumX, kSpringSumY, kSpringSumZ};
  write_records(b.pushes.fish, end - begin, kPushRows, out);
  write_records(b.totals.fish, end - begin, kTotalRows, out);
}

}  // namespace
}  // namespace shoal
