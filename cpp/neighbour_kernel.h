// The neighbour kernel's inputs and outputs: what one fish senses of the others.
//
// The kernel (neighbour_kernel_impl.h, compiled once per SIMD path, see simd_path.h) walks the
// grid cells round the fish, keeps the neighbours within its perception radius, and sums what
// steering needs: the nearest neighbour, the personal-space push between body axes, and the
// visible neighbours' headings and pair springs (steering.h has the model). Plain data only:
// the kernels are compiled with different instruction sets and share no inline code.
#pragma once

#include "grid_view.h"

namespace shoal {

/// Readable elements past `count` in each snapshot array: the kernel loads eight lanes at a
/// time and masks the ones past the end.
constexpr int kSnapshotPadding = 8;

/// Slots per block of neighbour-list storage.
constexpr int kListBlock = 256;
/// Readable entries past the end of each list block.
constexpr int kListPadding = 8;

/// Verlet lists (neighbour_lists.h): each slot's candidate neighbours, a superset of those
/// within its perception radius, as record offsets (slot << kRecordShift, bytes). Slot s's are
/// blocks[s / kListBlock][begin[s] + k], k < size[s]; each block is readable kListPadding
/// entries past its last. blocks null: none.
struct NeighbourListView {
  const int* const* blocks = nullptr;
  const int* begin = nullptr;
  const int* size = nullptr;
};

/// A fish's record in the snapshot: the floats at these offsets.
enum RecordField {
  kRecordX, kRecordY, kRecordZ,     // m
  kRecordHx, kRecordHy, kRecordHz,  // unit heading
  kRecordLength,                    // m
  kRecordSpeed,                     // m/s
  kRecordFloats
};
/// A slot's record starts slot << kRecordShift bytes into the snapshot's records: the kernels
/// keep neighbours as such offsets, which address a record with no arithmetic.
constexpr int kRecordShift = 5;
static_assert((1 << kRecordShift) == kRecordFloats * sizeof(float), "a record is 32 bytes");

/// The school in the grid's sorted order, and the grid over it: positions as struct of arrays
/// (the grid rows are scanned eight fish at a time), and each fish's whole state as one record
/// (a neighbour found is read whole, eight records at a time). The fish in each slot senses the
/// others; its own slot, at distance zero, is skipped with every other fish at distance zero.
struct NeighbourData {
  const float* x;  // m
  const float* y;
  const float* z;
  const float* record;  // kRecordFloats a slot
  GridView grid;
  NeighbourListView lists;  // read instead of the grid when there are some
  float perception_radius;   // L
  float optimal_distance;    // L
  float collision_distance;  // L
  float body_half_width;     // L, of the body the least clearance keeps clear
  float body_half_height;    // L
  float cos_half_view;       // cosine of half the field of view
  /// 1: skip the exact early-outs of the personal-space test (for testing that they change
  /// nothing); 0 in normal use.
  int exhaustive_contacts;
};

/// The least-clearance constraint keeps each fish's body clear round its axis: an elliptic
/// cylinder as wide and as deep as the fish at its widest (body_width, body_depth; the add-on's
/// mesh, a mackerel's, is 0.11 L wide and 0.21 L deep at a third of its length, the defaults),
/// kept upright: its height along the world's up made square to the heading. (The bank into a
/// turn, at most max_bank, 0.3 rad by default, is left out: tilted that far the default ellipse
/// reaches at most 0.015 L further in some direction, within the room.) Room kept between two
/// such bodies besides (L, of the fish that moves): one substep's turn. With the defaults the
/// least gap between two axes side by side is 0.15 L, one above the other 0.25 L.
constexpr float kClearanceRoom = 0.04f;

/// Sums over the neighbours within perception range, as the kernel writes them: field f of the
/// k-th fish of a call at sums[f * kSenseStride + k], a struct of arrays, which is how a motion
/// block holds them (MotionBlock::senses): the kernel writes straight into the block that steers
/// and moves the fish, and nothing is copied in between. (The block's lanes were filled from an
/// array of structs of these sums, with each fish's state, value by value: 4.4 % of a step's
/// time, measured by doing it twice, and the sums are 18 of a fish's 33 values. Written in
/// place: 2,447 -> 2,421 instructions a fish-step at 10,000 fish; one thread pinned, in turns,
/// 0.984x the step time (median of 16 runs), 0.971x (least); 2026-12-21.)
enum SenseField {
  kNearestX, kNearestY, kNearestZ,           // m, toward the nearest neighbour (0 if none)
  kNearestDistance2,                         // m^2, infinity if none
  kPersonalX, kPersonalY, kPersonalZ,        // sum of the pushes out of personal space, each of size <= 1
  kSeparationX, kSeparationY, kSeparationZ,  // m, the move out of bodies closer than the least clearance now
  kHeadingSumX, kHeadingSumY, kHeadingSumZ,  // visible neighbours' headings
  kSpringSumX, kSpringSumY, kSpringSumZ,     // m, visible neighbours' f(r) = (|r| - D) r / |r|
  kVisible,                                  // within the field of view (a count, exact in float)
  kSensed,                                   // in every direction (likewise)
  kSenseFields
};
/// Fish a call may sense: a motion block's lanes (MotionBlock::kLanes).
constexpr int kSenseStride = 64;

}  // namespace shoal
