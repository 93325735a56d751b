cmake_minimum_required(VERSION 3.18)
project(shoal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# GLM is header-only: Debian's libglm-dev ships a CMake package; fall back to the header.
find_package(glm CONFIG QUIET)
if(NOT TARGET glm::glm)
  find_path(GLM_INCLUDE_DIR glm/glm.hpp REQUIRED)
  add_library(glm::glm INTERFACE IMPORTED)
  set_target_properties(glm::glm PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${GLM_INCLUDE_DIR}")
endif()

# The core: pure C++17 and GLM, no Python.
add_library(shoal_core STATIC
  cpp/coefficients.cpp
  cpp/kernels_avx2.cpp
  cpp/kernels_avx512.cpp
  cpp/kernels_baseline.cpp
  cpp/motion.cpp
  cpp/navigation_field.cpp
  cpp/nearest_neighbours.cpp
  cpp/number_text.cpp
  cpp/neighbour_lists.cpp
  cpp/params.cpp
  cpp/school.cpp
  cpp/school_spawn.cpp
  cpp/simd_path.cpp
  cpp/steering.cpp
  cpp/surroundings.cpp
  cpp/swim_wave.cpp
  cpp/thread_pool.cpp
  cpp/triangle_mesh.cpp
  cpp/uniform_grid.cpp
)
target_include_directories(shoal_core PUBLIC cpp)
target_link_libraries(shoal_core PUBLIC glm::glm)
# Hidden: the module is the only thing linking the core, so its calls into the core are direct,
# not through the PLT (a call to School::set_lane per fish and substep was an indirect jump).
set_target_properties(shoal_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                            VISIBILITY_INLINES_HIDDEN ON)
find_package(Threads REQUIRED)
target_link_libraries(shoal_core PUBLIC Threads::Threads)
# Determinism: no fused multiply-add contraction, so the compiler cannot change results
# between builds or code paths. Baseline x86-64 only: no flags for the build machine's own CPU.
target_compile_options(shoal_core PRIVATE -ffp-contract=off -Wall -Wextra)
# The SIMD kernels are compiled three times from one source (simd_path.h): the baseline file with
# the flags above, and these for AVX2 and AVX-512, which run only after a CPU check at run time.
set_source_files_properties(cpp/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
# (GCC 12's AVX-512 intrinsics pass _mm512_undefined_* as the merge source of unmasked
# operations, which its -Wmaybe-uninitialized reports at every use: GCC bug 105593.)
set_source_files_properties(cpp/kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS
                            "-mavx2;-mfma;-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw;-Wno-maybe-uninitialized")

option(SHOAL_BUILD_PYTHON "Build the Python module shoal._core" ON)
if(SHOAL_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE python/bindings.cpp)
  target_link_libraries(_core PRIVATE shoal_core)
  target_compile_options(_core PRIVATE -ffp-contract=off)
  if(SKBUILD)
    install(TARGETS _core LIBRARY DESTINATION shoal)
  else()
    # A plain CMake build puts the module beside the package sources' copy in the build tree.
    set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python/shoal")
    file(GLOB SHOAL_PY_SOURCES CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/python/shoal/*.py" "${CMAKE_SOURCE_DIR}/python/shoal/*.pyi" "${CMAKE_SOURCE_DIR}/python/shoal/py.typed")
    add_custom_target(shoal_python_sources ALL
      COMMAND ${CMAKE_COMMAND} -E make_directory "${CMAKE_BINARY_DIR}/python/shoal"
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${SHOAL_PY_SOURCES} "${CMAKE_BINARY_DIR}/python/shoal/"
      DEPENDS ${SHOAL_PY_SOURCES})
  endif()
endif()
