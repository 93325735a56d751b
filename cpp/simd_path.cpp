#include "simd_path.h"

#include <atomic>
#include <cstdlib>
#include <stdexcept>

namespace shoal {

namespace {

bool cpu_runs_avx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

// (libgcc's check includes the operating system's: that it saves the 512-bit registers.)
bool cpu_runs_avx512() {
  return cpu_runs_avx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
}

const Kernels* best() {
  if (cpu_runs_avx512()) return &kKernelsAvx512;
  return cpu_runs_avx2() ? &kKernelsAvx2 : &kKernelsBaseline;
}

// SHOAL_SIMD's value that names a path below the best: baseline, or avx2 on an AVX-512 CPU.
const Kernels* named_below_best(const std::string& name) {
  if (name == "baseline") return &kKernelsBaseline;
  if (name == "avx2" && cpu_runs_avx2()) return &kKernelsAvx2;
  return nullptr;
}

const char* environment_value() {
  const char* v = std::getenv("SHOAL_SIMD");
  return v && *v ? v : nullptr;
}

const Kernels* from_environment() {
  const char* v = environment_value();
  if (v) {
    if (const Kernels* named = named_below_best(v)) return named;
  }
  return best();  // "avx512", "auto", unset, or a name we warn about
}

std::atomic<const Kernels*>& active() {
  static std::atomic<const Kernels*> path{from_environment()};
  return path;
}

std::atomic<bool> early_outs{true};

}  // namespace

const Kernels& kernels() { return *active().load(std::memory_order_relaxed); }

std::vector<std::string> available_simd_paths() {
  std::vector<std::string> paths{kKernelsBaseline.name};
  if (cpu_runs_avx2()) paths.push_back(kKernelsAvx2.name);
  if (cpu_runs_avx512()) paths.push_back(kKernelsAvx512.name);
  return paths;
}

void set_simd_path(const std::string& name) {
  if (name == "auto") {
    active().store(best());
  } else if (name == "baseline") {
    active().store(&kKernelsBaseline);
  } else if (name == "avx2") {
    if (!cpu_runs_avx2()) throw std::invalid_argument("simd path avx2 needs a CPU with AVX2 and FMA, and this one lacks at least one of them");
    active().store(&kKernelsAvx2);
  } else if (name == "avx512") {
    if (!cpu_runs_avx512()) {
      throw std::invalid_argument("simd path avx512 needs a CPU with AVX-512 F, VL, DQ and BW, and this one lacks at least one of them");
    }
    active().store(&kKernelsAvx512);
  } else {
    throw std::invalid_argument("simd path must be 'auto', 'baseline', 'avx2' or 'avx512', got '" + name + "'");
  }
}

std::string simd_environment_problem() {
  const char* v = environment_value();
  if (!v) return "";
  const std::string s(v);
  if (s == "auto" || s == "baseline") return "";
  if (s == "avx2") return cpu_runs_avx2() ? "" : "SHOAL_SIMD=avx2, but this CPU lacks AVX2 or FMA: running the baseline path";
  if (s == "avx512") {
    return cpu_runs_avx512() ? "" : "SHOAL_SIMD=avx512, but this CPU lacks AVX-512 F, VL, DQ or BW: running the " +
                                        std::string(best()->name) + " path";
  }
  return "SHOAL_SIMD must be 'auto', 'baseline', 'avx2' or 'avx512', got '" + s + "': running the " +
         std::string(best()->name) + " path";
}

void set_contact_early_outs(bool enabled) { early_outs.store(enabled); }
bool contact_early_outs() { return early_outs.load(std::memory_order_relaxed); }

}  // namespace shoal
