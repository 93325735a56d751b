// Run-time choice between the SIMD paths of the kernels.
//
// Each kernel is compiled three times from one source: for baseline x86-64 (SSE2, which every
// x86-64 CPU has), for AVX2 (with FMA) and for AVX-512 (F, VL, DQ, BW). The best path the CPU
// can run runs, unless the environment variable SHOAL_SIMD (or set_simd_path) names a lower
// one. All paths do the same IEEE operations in the same order, lane for lane, and sum lanes in
// a fixed order, so a school steps to the same bits on any; only the speed differs.
#pragma once

#include <string>
#include <vector>

#include "coefficients.h"
#include "motion_block.h"
#include "neighbour_kernel.h"

namespace shoal {

/// One path's kernels. Plain data: the AVX2 and AVX-512 tables may be read, and their functions
/// called, only after the CPU check.
struct Kernels {
  const char* name;  // "baseline", "avx2" or "avx512"
  /// The sums of the fish in sorted slots [begin, end), at most kSenseStride of them, into out
  /// (neighbour_kernel.h, SenseField: field f of fish begin + k at out[f * kSenseStride + k]).
  void (*sense_neighbours)(const NeighbourData& data, int begin, int end, float* out);
  /// The slots j within radius + skin[j] (m) of `slot` (excluding any at distance zero) through the
  /// grid, into out[0, capacity) as record offsets (j << kRecordShift, neighbour_kernel.h); returns
  /// how many there are: all were written if that plus kLanes is at most `capacity`. max_skin (m)
  /// is at least skin[j] of every such j (the widest skin near the slot, neighbour_lists.cpp); skin
  /// is in slot order and readable kSnapshotPadding past the last slot.
  int (*list_neighbours)(const NeighbourData& data, int slot, float radius, const float* skin, float max_skin,
                         int* out, int capacity);
  /// Bone angles (rad) of `count` fish: out[10 i + k] = scale[i] sin(phase[i] - delay[k])
  /// amplitude[k] + bend[i] arc[k], from the wave's per-bone cos(delay), sin(delay).
  void (*wave_angles)(const float* phase, const float* scale, const float* bend, int count,
                      const float* amplitude, const float* cos_delay, const float* sin_delay,
                      const float* arc, float* out_angles);
  /// The school's steering requests of the first `count` fish of `block` (motion_block.h): the
  /// boundary, collision, alignment and schooling requests; flee and goal set to zero (the
  /// scene's requests are the caller's).
  void (*steer)(MotionBlock* block, int count, const Coefficients& c);
  /// Reynolds' prioritised allocation of the requests of the first `count` fish of `block`
  /// within max_acceleration plus each fish's escape budget (L/s^2) times its length, into
  /// block->steering.
  void (*allocate)(MotionBlock* block, int count, float max_acceleration);
  /// The state of the first `count` fish of `block` from `count` fish's Kinematics (motion.h),
  /// consecutive in memory from `state` (MotionBlock::kStateFloats floats a fish), and back.
  void (*load_state)(MotionBlock* block, int count, const float* state);
  void (*store_state)(const MotionBlock* block, int count, float* state);
  /// Advances the first `count` fish of `block` by one substep of dt (s) (motion.h);
  /// `smoothing` is 1 - exp(-dt / turn_smoothing).
  void (*integrate)(MotionBlock* block, int count, float dt, float smoothing, const Coefficients& c);
  /// For the tests of the kernels' elementary functions (simd_math_impl.h): function 0 sin,
  /// 1 cos, 2 ln of x[0, count); 3 atan2(y, x); into out.
  void (*elementary)(int function, const float* x, const float* y, int count, float* out);
};

extern const Kernels kKernelsBaseline;
extern const Kernels kKernelsAvx2;
extern const Kernels kKernelsAvx512;

/// The kernels of the path in use. The first call picks it: the best the CPU can run, or the
/// one SHOAL_SIMD names ("baseline", "avx2", "avx512", "auto") if the CPU can run it.
const Kernels& kernels();

/// Paths this CPU can run, baseline first.
std::vector<std::string> available_simd_paths();

/// Switches path: "baseline", "avx2", "avx512", or "auto" (the best this CPU runs). Throws
/// std::invalid_argument for another name or a path the CPU cannot run.
void set_simd_path(const std::string& name);

/// What SHOAL_SIMD asked for and could not be honoured (an unknown name, or a path the CPU
/// cannot run), or empty.
std::string simd_environment_problem();

/// Whether the personal-space test takes its exact early-outs (default true); false runs the
/// full closest-point test for every sensed pair, for tests that the early-outs change nothing.
void set_contact_early_outs(bool enabled);
bool contact_early_outs();

}  // namespace shoal
