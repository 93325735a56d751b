// The kernels for AVX-512: this file alone is compiled with -mavx512f -mavx512vl -mavx512dq
// -mavx512bw (and -mavx2 -mfma; CMakeLists.txt), and nothing in it runs unless simd_path.cpp
// has found all of them on the CPU. The eight-lane packs are AVX2's (simd_pack_avx2.h), which
// the compiler encodes for AVX-512 with its 32 registers; the 64-bit lanes of the random turn's
// mixer are native (simd_wide_avx512.h). No fused multiply-add, as on AVX2: the results are the baseline's to
// the bit.
#include "simd_pack_avx2.h"
#include "simd_wide_avx512.h"

#include "motion_kernel_impl.h"
#include "neighbour_kernel_impl.h"
#include "simd_path.h"
#include "steering_kernel_impl.h"
#include "wave_kernel_impl.h"

namespace shoal {

extern const Kernels kKernelsAvx512 = {"avx512", &sense_neighbours_impl, &list_neighbours_impl, &wave_angles_impl,
                                         &steer_impl, &allocate_impl, &load_state_impl, &store_state_impl,
                                         &integrate_impl, &elementary_impl};

}  // namespace shoal
