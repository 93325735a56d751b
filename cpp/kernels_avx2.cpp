// The kernels for AVX2: this file alone is compiled with -mavx2 -mfma (CMakeLists.txt), and
// nothing in it runs unless simd_path.cpp has found AVX2 and FMA on the CPU. FMA is enabled
// only so that the path is the one CPUs with AVX2 run best; the kernels contain no fused
// multiply-add (-ffp-contract=off, and none in simd_pack_avx2.h), so results are the
// baseline's to the bit.
#include "simd_pack_avx2.h"

#include "motion_kernel_impl.h"
#include "neighbour_kernel_impl.h"
#include "simd_path.h"
#include "steering_kernel_impl.h"
#include "wave_kernel_impl.h"

namespace shoal {

extern const Kernels kKernelsAvx2 = {"avx2", &sense_neighbours_impl, &list_neighbours_impl, &wave_angles_impl,
                                         &steer_impl, &allocate_impl, &load_state_impl, &store_state_impl,
                                         &integrate_impl, &elementary_impl};

}  // namespace shoal
