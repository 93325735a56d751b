#include "simd_path.h"

#include <atomic>
#include <cstdlib>
#include <stdexcept>

namespace shoal {

namespace {

bool cpu_runs_baseline() { return true; }

bool cpu_runs_avx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

// (libgcc's check includes the operating system's: that it saves the 512-bit registers.)
bool cpu_runs_avx512() {
  return cpu_runs_avx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
}

// The paths, each faster than the one before where the CPU runs it.
struct Path {
  const Kernels* kernels;
  bool (*cpu_runs)();
  const char* needs;  // what the CPU must have, for messages
};
const Path kPaths[] = {
    {&kKernelsBaseline, cpu_runs_baseline, "x86-64"},
    {&kKernelsAvx2, cpu_runs_avx2, "AVX2 and FMA"},
    {&kKernelsAvx512, cpu_runs_avx512, "AVX-512 F, VL, DQ and BW"},
};
constexpr const char* kNames = "'auto', 'baseline', 'avx2' or 'avx512'";

const Kernels* best() {
  const Kernels* found = nullptr;
  for (const Path& p : kPaths) {
    if (p.cpu_runs()) found = p.kernels;
  }
  return found;
}

const Path* named(const std::string& name) {
  for (const Path& p : kPaths) {
    if (name == p.kernels->name) return &p;
  }
  return nullptr;
}

const char* environment_value() {
  const char* v = std::getenv("SHOAL_SIMD");
  return v && *v ? v : nullptr;
}

// The path SHOAL_SIMD names if the CPU runs it, else the best ("auto", unset, or a name
// simd_environment_problem warns about).
const Kernels* from_environment() {
  const char* v = environment_value();
  const Path* p = v ? named(v) : nullptr;
  return p && p->cpu_runs() ? p->kernels : best();
}

std::atomic<const Kernels*>& active() {
  static std::atomic<const Kernels*> path{from_environment()};
  return path;
}

std::atomic<bool> early_outs{true};

}  // namespace

const Kernels& kernels() { return *active().load(std::memory_order_relaxed); }

std::vector<std::string> available_simd_paths() {
  std::vector<std::string> paths;
  for (const Path& p : kPaths) {
    if (p.cpu_runs()) paths.push_back(p.kernels->name);
  }
  return paths;
}

void set_simd_path(const std::string& name) {
  if (name == "auto") {
    active().store(best());
    return;
  }
  const Path* p = named(name);
  if (!p) throw std::invalid_argument("simd path must be " + std::string(kNames) + ", got '" + name + "'");
  if (!p->cpu_runs()) {
    throw std::invalid_argument("simd path " + name + " needs a CPU with " + p->needs +
                                ", and this one lacks at least one of them");
  }
  active().store(p->kernels);
}

std::string simd_environment_problem() {
  const char* v = environment_value();
  if (!v) return "";
  const std::string s(v);
  const std::string running = ": running the " + std::string(best()->name) + " path";
  if (s == "auto") return "";
  const Path* p = named(s);
  if (!p) return "SHOAL_SIMD must be " + std::string(kNames) + ", got '" + s + "'" + running;
  if (!p->cpu_runs()) {
    return "SHOAL_SIMD=" + s + " needs a CPU with " + p->needs + ", and this one lacks at least one of them" + running;
  }
  return "";
}

void set_contact_early_outs(bool enabled) { early_outs.store(enabled); }
bool contact_early_outs() { return early_outs.load(std::memory_order_relaxed); }

}  // namespace shoal
