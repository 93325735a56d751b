// The plain Boids kernel the performance issue measures shoal against ("a tuned C++ neighbour
// kernel ... about 12 million fish-steps a second at 10,000 to 100,000 fish with 10 - 30
// neighbours"), written the way the issue says to write one, so that this machine's figure for it
// can be printed beside shoal's in the same run (bench/run.py) instead of quoted:
//   - a uniform grid of cells as wide as the perception radius, rebuilt every step by a counting
//     sort over the threads, the fish data reordered into cell order;
//   - per fish, the 3 x 3 rows of three cells along x about its cell as nine contiguous runs;
//   - AVX2/FMA for the pair loop, eight neighbours a pack, masked sums;
//   - both cores (OpenMP), no allocation per step.
// Per pair it does what a plain Boids kernel does and no more: the distance test, the neighbours'
// velocity sum (alignment) and a spring toward an optimal distance D, (|r| - D) r / |r| (the
// paper's attraction and separation in one term, which holds the school's density steady:
// classic Boids' cohesion and inverse-square separation let it collapse within seconds). None of
// shoal's body contacts, look-ahead, field of view, nearest neighbour, Verlet lists, wander
// noise, turn limits or swimming: a yardstick for what this machine does with the recipe,
// not a model of fish.
//
//   c++ -O3 -std=c++17 -mavx2 -mfma -fopenmp bench/plain_boids.cpp -o plain_boids
//   ./plain_boids FISH STEPS THREADS   -> one line of JSON: five blocks' seconds,
//                                         their median's fish_steps_per_s, the mean neighbours
// It first checks its grid scan against a brute-force count of every fish's neighbours (3,000 fish)
// and exits 1 if they differ.
#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

constexpr float kLength = 0.2f;               // m, shoal's default body length
constexpr float kRadius = 1.5f * kLength;     // m, shoal's default perception radius
// m, the spring's rest length. For neighbours spread evenly through the sphere of radius R the
// mean spring is zero at D = 3 R / 4 (their mean distance) whatever the density; a little above it
// the school holds its density (about 23 neighbours a fish over 20 s at 10,000 and 100,000 fish).
constexpr float kOptimal = 0.8f * kRadius;
constexpr float kSpeed = 2.0f * kLength;      // m/s, cruising
constexpr float kDt = 0.01f;                  // s, shoal's substep
// Fish per m^3 for about 24 sensed neighbours, shoal's default school's count:
// 24 / (4/3 pi R^3).
constexpr float kDensity = 24.0f / (4.18879f * kRadius * kRadius * kRadius);

struct Fish {  // struct of arrays, in cell order after each sort
  std::vector<float> x, y, z, vx, vy, vz;
  void resize(int n) {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz}) v->assign(n + 8, 0.0f);  // +8: a pack's overrun
  }
};

float hsum(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}

struct School {
  int n;
  Fish now, next;
  std::vector<int> cell_of, start, counts;  // counts: per thread and cell
  int dims[3];
  float lo[3];
  long long sensed = 0;

  explicit School(int count) : n(count) {
    now.resize(n);
    next.resize(n);
    cell_of.resize(n);
    // A polarised school filling a sphere at the density above.
    const float r = std::cbrt(n / kDensity / 4.18879f);
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int i = 0; i < n; ++i) {
      float p[3];
      do {
        for (float& c : p) c = u(rng);
      } while (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] > 1.0f);
      now.x[i] = r * p[0], now.y[i] = r * p[1], now.z[i] = r * p[2];
      now.vx[i] = kSpeed, now.vy[i] = 0.1f * kSpeed * u(rng), now.vz[i] = 0.1f * kSpeed * u(rng);
    }
  }

  // Counting sort into cells of side kRadius, over the threads: each counts its share of the
  // fish per cell, the prefix sums run over (cell, thread), each scatters its share.
  void sort(int threads) {
    const float* p[3] = {now.x.data(), now.y.data(), now.z.data()};
    for (int a = 0; a < 3; ++a) {
      float l = 1e30f, h = -1e30f;
#pragma omp parallel for reduction(min : l) reduction(max : h) num_threads(threads)
      for (int i = 0; i < n; ++i) l = std::min(l, p[a][i]), h = std::max(h, p[a][i]);
      lo[a] = l;
      dims[a] = int((h - l) / kRadius) + 1;
    }
    const int cells = dims[0] * dims[1] * dims[2];
    counts.assign(std::size_t(cells) * threads, 0);
    start.assign(cells + 1, 0);
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      int* const mine = counts.data() + std::size_t(t) * cells;
#pragma omp for schedule(static)
      for (int i = 0; i < n; ++i) {
        const int c[3] = {int((now.x[i] - lo[0]) / kRadius), int((now.y[i] - lo[1]) / kRadius),
                          int((now.z[i] - lo[2]) / kRadius)};
        cell_of[i] = c[0] + dims[0] * (c[1] + dims[1] * c[2]);
        ++mine[cell_of[i]];
      }
#pragma omp single
      {
        int sum = 0;
        for (int c = 0; c < cells; ++c) {
          start[c] = sum;
          for (int k = 0; k < threads; ++k) {
            const int here = counts[std::size_t(k) * cells + c];
            counts[std::size_t(k) * cells + c] = sum;
            sum += here;
          }
        }
        start[cells] = sum;
      }
#pragma omp for schedule(static)
      for (int i = 0; i < n; ++i) {
        const int s = mine[cell_of[i]]++;
        next.x[s] = now.x[i], next.y[s] = now.y[i], next.z[s] = now.z[i];
        next.vx[s] = now.vx[i], next.vy[s] = now.vy[i], next.vz[s] = now.vz[i];
      }
    }
    std::swap(now, next);
  }

  // Fish i's neighbour sums over sorted [begin, end), eight at a time.
  struct Sums {
    __m256 count, vx, vy, vz, sx, sy, sz;
  };
  void run(int i, int begin, int end, Sums& s) const {
    const __m256 px = _mm256_set1_ps(now.x[i]), py = _mm256_set1_ps(now.y[i]), pz = _mm256_set1_ps(now.z[i]);
    const __m256 r2 = _mm256_set1_ps(kRadius * kRadius), optimal = _mm256_set1_ps(kOptimal);
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    for (int j = begin; j < end; j += 8) {
      const __m256 live = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(end - j), lane));
      const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(&now.x[j]), px);
      const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(&now.y[j]), py);
      const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(&now.z[j]), pz);
      const __m256 d2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
      const __m256 in = _mm256_and_ps(live, _mm256_and_ps(_mm256_cmp_ps(d2, r2, _CMP_LT_OQ),
                                                          _mm256_cmp_ps(d2, zero, _CMP_GT_OQ)));
      s.count = _mm256_add_ps(s.count, _mm256_and_ps(in, one));
      s.vx = _mm256_add_ps(s.vx, _mm256_and_ps(in, _mm256_loadu_ps(&now.vx[j])));
      s.vy = _mm256_add_ps(s.vy, _mm256_and_ps(in, _mm256_loadu_ps(&now.vy[j])));
      s.vz = _mm256_add_ps(s.vz, _mm256_and_ps(in, _mm256_loadu_ps(&now.vz[j])));
      // The spring: (d - D) / d times r, for the neighbours (d > 0 for them).
      const __m256 d = _mm256_sqrt_ps(d2);
      const __m256 stretch = _mm256_and_ps(in, _mm256_div_ps(_mm256_sub_ps(d, optimal), d));
      s.sx = _mm256_fmadd_ps(stretch, dx, s.sx);
      s.sy = _mm256_fmadd_ps(stretch, dy, s.sy);
      s.sz = _mm256_fmadd_ps(stretch, dz, s.sz);
    }
  }

  void steer(int i, int* sensed_i) {
    Sums s;
    for (__m256* v : {&s.count, &s.vx, &s.vy, &s.vz, &s.sx, &s.sy, &s.sz}) *v = _mm256_setzero_ps();
    const int c[3] = {int((now.x[i] - lo[0]) / kRadius), int((now.y[i] - lo[1]) / kRadius),
                      int((now.z[i] - lo[2]) / kRadius)};
    const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, dims[0] - 1);
    for (int z = std::max(c[2] - 1, 0); z <= std::min(c[2] + 1, dims[2] - 1); ++z) {
      for (int y = std::max(c[1] - 1, 0); y <= std::min(c[1] + 1, dims[1] - 1); ++y) {
        const int row = dims[0] * (y + dims[1] * z);
        run(i, start[row + x0], start[row + x1 + 1], s);
      }
    }
    const float k = hsum(s.count);
    *sensed_i = int(k);
    float ax = 0.0f, ay = 0.0f, az = 0.0f;
    if (k > 0.0f) {
      // Alignment toward the neighbours' mean velocity and the mean spring (both 1/s^2).
      const float inv = 1.0f / k;
      ax = 2.0f * (hsum(s.vx) * inv - now.vx[i]) + 1.0f * hsum(s.sx) * inv;
      ay = 2.0f * (hsum(s.vy) * inv - now.vy[i]) + 1.0f * hsum(s.sy) * inv;
      az = 2.0f * (hsum(s.vz) * inv - now.vz[i]) + 1.0f * hsum(s.sz) * inv;
    }
    float vx = now.vx[i] + kDt * ax, vy = now.vy[i] + kDt * ay, vz = now.vz[i] + kDt * az;
    const float speed = std::sqrt(vx * vx + vy * vy + vz * vz);
    const float scale = speed > 0.0f ? kSpeed / speed : 0.0f;  // cruising speed held
    vx *= scale, vy *= scale, vz *= scale;
    next.vx[i] = vx, next.vy[i] = vy, next.vz[i] = vz;
    next.x[i] = now.x[i] + kDt * vx, next.y[i] = now.y[i] + kDt * vy, next.z[i] = now.z[i] + kDt * vz;
  }

  void step(int threads) {
    sort(threads);
    long long total = 0;
#pragma omp parallel for schedule(static) reduction(+ : total) num_threads(threads)
    for (int i = 0; i < n; ++i) {
      int k = 0;
      steer(i, &k);
      total += k;
    }
    sensed = total;
    std::swap(now, next);
  }

  // Whether one step's grid scan senses, for every fish, as many neighbours as a brute-force
  // count over all pairs does (the same float operations for d^2, so the same pairs).
  bool senses_as_brute_force(int threads) {
    sort(threads);
    for (int i = 0; i < n; ++i) {
      int k = 0;
      steer(i, &k);
      int want = 0;
      for (int j = 0; j < n; ++j) {
        const float dx = now.x[j] - now.x[i], dy = now.y[j] - now.y[i], dz = now.z[j] - now.z[i];
        const float d2 = std::fma(dz, dz, std::fma(dy, dy, dx * dx));
        want += d2 < kRadius * kRadius && d2 > 0.0f;
      }
      if (k != want) {
        std::fprintf(stderr, "plain_boids: fish %d senses %d neighbours, brute force %d\n", i, k, want);
        return false;
      }
    }
    std::swap(now, next);
    return true;
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: plain_boids FISH STEPS THREADS\n");
    return 2;
  }
  const int n = std::atoi(argv[1]), steps = std::atoi(argv[2]), threads = std::atoi(argv[3]);
  if (n < 1 || steps < 1 || threads < 1) {
    std::fprintf(stderr, "plain_boids: FISH, STEPS and THREADS must be positive integers\n");
    return 2;
  }
  // The kernel checked first, on a small school after a few steps.
  School small(3000);
  for (int s = 0; s < 5; ++s) small.step(threads);
  if (!small.senses_as_brute_force(threads)) return 1;
  School school(n);
  for (int s = 0; s < 20; ++s) school.step(threads);  // warm-up
  // The median of five blocks of `steps` steps.
  std::vector<double> seconds;
  double neighbours = 0.0;
  for (int block = 0; block < 5; ++block) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) school.step(threads);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    neighbours += double(school.sensed) / n / 5.0;
  }
  std::printf("{\"fish\": %d, \"steps\": %d, \"threads\": %d, \"neighbours\": %.2f, \"block_seconds\": [", n, steps,
              threads, neighbours);
  for (int b = 0; b < 5; ++b) std::printf("%s%.6f", b ? ", " : "", seconds[b]);
  std::sort(seconds.begin(), seconds.end());
  std::printf("], \"fish_steps_per_s\": %.1f}\n", double(n) * steps / seconds[2]);
  return 0;
}
