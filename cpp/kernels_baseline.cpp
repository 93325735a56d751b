// The kernels for baseline x86-64 (SSE2): compiled with the project's default flags.
#include "simd_pack_baseline.h"

#include "motion_kernel_impl.h"
#include "neighbour_kernel_impl.h"
#include "simd_path.h"
#include "steering_kernel_impl.h"
#include "wave_kernel_impl.h"

namespace shoal {

extern const Kernels kKernelsBaseline = {"baseline", &sense_neighbours_impl, &list_neighbours_impl, &wave_angles_impl,
                                         &steer_impl, &allocate_impl, &load_state_impl, &store_state_impl,
                                         &integrate_impl, &elementary_impl};

}  // namespace shoal
