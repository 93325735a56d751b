// The spawn: each fish's traits, heading and place at the start. Every fish starts inside the
// container (a closed mesh, or the box or sphere of the parameters) and clear of the obstacles,
// its whole body, or the school is not made: std::invalid_argument says how many fish there is
// room for.
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "number_text.h"
#include "random.h"
#include "school.h"

namespace shoal {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Draws a scattered fish (spawn_radius) has to land inside the container and clear of the
// obstacles. At 256, a fish gives up with probability under 1e-5 while at least 1 / 22 of the
// spawn sphere is open to it ((1 - 1/22)^256 = 7e-6), and a school fails on a sphere mostly
// outside the tank, as it should, within some 256 N draws.
constexpr int kScatterDraws = 256;
// A scattered fish's draws: counters 10 - 17 of its spawn stream the first time, 64 on each
// time after, clear of the counters 0 - 9 of its other draws.
constexpr std::uint64_t kScatterCounter = 10;
constexpr std::uint64_t kScatterStride = 64;

// Random streams: each fish has its own, one per purpose, so that no draw depends on another.
std::uint64_t spawn_stream(int fish) { return 8ULL * std::uint64_t(fish); }
std::uint64_t wander_stream(int fish) { return 8ULL * std::uint64_t(fish) + 1; }

// A normal sample truncated at three standard deviations, so spreads cannot give a fish a
// negative length.
double truncated_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter) {
  return std::clamp(random_normal(seed, stream, counter), -3.0, 3.0);
}

// A length for a message, to three significant digits (the spacing follows the mean length).
std::string metres(double m) { return three_digits(m) + " m"; }

// Lattice steps for a ball of n sites, and two more.
int ball_half(double n) { return int(std::ceil(std::cbrt(3.0 * n / (4.0 * kPi)))) + 2; }

}  // namespace

std::vector<School::SpawnSite> School::lattice_sites(int half) {
  std::vector<SpawnSite> sites;
  sites.reserve(std::size_t(2 * half + 1) * (2 * half + 1) * (2 * half + 1));
  int index = 0;
  for (int i = -half; i <= half; ++i)
    for (int j = -half; j <= half; ++j)
      for (int k = -half; k <= half; ++k) sites.push_back({1LL * i * i + 1LL * j * j + 1LL * k * k, index++, i, j, k});
  std::sort(sites.begin(), sites.end(), [](const SpawnSite& a, const SpawnSite& b) {
    return a.r2 != b.r2 ? a.r2 < b.r2 : a.index < b.index;
  });
  return sites;
}

void School::spawn() {
  const int n = params_.count;
  size_state(n);
  draw_traits();
  // Places: the N points nearest the centre of a jittered lattice, spaced at the optimal
  // distance across the school and at least 1.4 body lengths along it, so that fish start
  // clear of each other's bodies. A caller's spawn_radius instead scatters them uniformly.
  SpawnLattice lattice;
  lattice.across = params_.optimal_distance * mean_length_;
  lattice.along = std::max(params_.optimal_distance, 1.4) * mean_length_;
  // With meshes or walls about, some sites are blocked: the lattice is made larger until enough
  // are clear, up to 64 times the volume of the school (in open water every site is clear).
  lattice.half = ball_half(n);
  lattice.max_half = meshes_or_walls() ? ball_half(64.0 * n) : lattice.half;
  const bool scattered = params_.spawn_radius > 0.0;
  if (!scattered) lattice.sites = lattice_sites(lattice.half);
  for (int i = 0; i < n; ++i) {
    const glm::vec3 heading = spawn_heading(i);
    glm::vec3 position;
    if (scattered ? !scatter_place(i, heading, &position) : !lattice_place(i, heading, &lattice, &position)) {
      throw std::invalid_argument(scattered ? no_scatter_room(i) : no_lattice_room(i, lattice));
    }
    Kinematics& k = state_[i];
    k.position = position;
    k.heading = heading;
    k.speed = float(params_.cruise_speed) * traits_[i].length;
    k.phase = float(2.0 * kPi * random_uniform(params_.seed, spawn_stream(i), 6));
    k.yaw_rate = 0.0f;
  }
}

void School::size_state(int n) {
  fish_.resize(n);
  stored_.resize(n);
  for (int i = 0; i < n; ++i) fish_[i] = stored_[i] = i;
  traits_.resize(n);
  state_.resize(n);
  next_.resize(n);
  step_start_.resize(n);
  wander_keys_.resize(n);
  spare_fish_.resize(n);
  spare_traits_.resize(n);
  spare_start_.resize(n);
  spare_keys_.resize(n);
  for (int i = 0; i < n; ++i) wander_keys_[i] = stream_key(params_.seed, wander_stream(i));
}

void School::draw_traits() {
  const std::uint64_t seed = params_.seed;
  double length_sum = 0.0;
  for (int i = 0; i < count(); ++i) {
    const std::uint64_t s = spawn_stream(i);
    FishTraits& t = traits_[i];
    t.length = float(params_.body_length * (1.0 + params_.body_length_spread * truncated_normal(seed, s, 0)));
    const double sw = params_.swimming_number * (1.0 + params_.swimming_number_spread * truncated_normal(seed, s, 2));
    t.swimming_number = float(std::max(sw, 0.1));
    length_sum += t.length;
    max_length_ = std::max(max_length_, t.length);
  }
  mean_length_ = float(length_sum / count());
}

glm::vec3 School::spawn_heading(int i) const {
  const std::uint64_t seed = params_.seed, s = spawn_stream(i);
  // Uniform over the cap within heading_spread of +X (cos theta uniform).
  const double cos_spread = std::cos(std::min(params_.heading_spread, kPi));
  const double cos_theta = 1.0 - random_uniform(seed, s, 4) * (1.0 - cos_spread);
  const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
  const double azimuth = 2.0 * kPi * random_uniform(seed, s, 5);
  glm::vec3 heading(float(cos_theta), float(sin_theta * std::cos(azimuth)), float(sin_theta * std::sin(azimuth)));
  if (std::fabs(heading.z) > c_.sin_max_pitch) {
    const float h = std::sqrt(heading.x * heading.x + heading.y * heading.y);
    const float cos_max = std::sqrt(1.0f - c_.sin_max_pitch * c_.sin_max_pitch);
    heading = h > 1e-6f ? glm::vec3(heading.x * cos_max / h, heading.y * cos_max / h, std::copysign(c_.sin_max_pitch, heading.z))
                        : glm::vec3(1.0f, 0.0f, 0.0f);
  }
  return glm::normalize(heading);
}

bool School::lattice_place(int i, const glm::vec3& heading, SpawnLattice* lattice, glm::vec3* out_position) const {
  const std::uint64_t seed = params_.seed, s = spawn_stream(i);
  const glm::dvec3 centre(params_.spawn_center[0], params_.spawn_center[1], params_.spawn_center[2]);
  const double jitter = 0.15, along = lattice->along, across = lattice->across;
  const double u[3] = {random_uniform(seed, s, 7), random_uniform(seed, s, 8), random_uniform(seed, s, 9)};
  for (;; ++lattice->next) {
    // Only the sites within `half` steps come in the order of every larger lattice: past them
    // the lattice grows (doubling, up to max_half, where its corners are taken too).
    if (lattice->next == lattice->sites.size() ||
        (lattice->half < lattice->max_half && lattice->sites[lattice->next].r2 > 1LL * lattice->half * lattice->half)) {
      if (lattice->half == lattice->max_half) return false;
      lattice->half = std::min(2 * lattice->half, lattice->max_half);
      lattice->sites = lattice_sites(lattice->half);
    }
    const SpawnSite& site = lattice->sites[lattice->next];
    if (!spawn_site_clear(glm::vec3(centre + glm::dvec3(site.i * along, site.j * across, site.k * across)))) continue;
    const glm::dvec3 p((site.i + jitter * (u[0] - 0.5)) * along, (site.j + jitter * (u[1] - 0.5)) * across,
                       (site.k + jitter * (u[2] - 0.5)) * across);
    const glm::vec3 position(centre + p);
    if (!body_fits(position, heading, traits_[i].length)) continue;
    *out_position = position;
    ++lattice->next;
    return true;
  }
}

bool School::scatter_place(int i, const glm::vec3& heading, glm::vec3* out_position) const {
  const std::uint64_t seed = params_.seed, s = spawn_stream(i);
  const glm::dvec3 centre(params_.spawn_center[0], params_.spawn_center[1], params_.spawn_center[2]);
  for (int draw = 0; draw < kScatterDraws; ++draw) {
    // Uniform in the ball: a uniform direction, and the radius as the cube root of a uniform.
    const std::uint64_t c = kScatterCounter + kScatterStride * std::uint64_t(draw);
    const glm::dvec3 g(random_normal(seed, s, c), random_normal(seed, s, c + 2), random_normal(seed, s, c + 4));
    const double radius = params_.spawn_radius * std::cbrt(random_uniform(seed, s, c + 6));
    const glm::dvec3 p = glm::length(g) > 0.0 ? g * (radius / glm::length(g)) : glm::dvec3(0.0);
    const glm::vec3 position(centre + p);
    if (spawn_site_clear(position) && body_fits(position, heading, traits_[i].length)) {
      *out_position = position;
      return true;
    }
  }
  return false;
}

bool School::spawn_site_clear(const glm::vec3& p) const {
  // Half a body length of clearance from every surface, outside obstacles, inside the tank;
  // inside the box or sphere.
  const float clearance = 0.5f * float(params_.body_length);
  glm::vec3 point, normal;
  if (const TriangleMesh* m = surroundings_.obstacles.get()) {
    if (m->closest_point(p, clearance, &point, &normal) || m->contains(p)) return false;
  }
  if (const TriangleMesh* m = surroundings_.container.get()) {
    if (m->closest_point(p, clearance, &point, &normal) || !m->contains(p)) return false;
  }
  return inside_walls(p);
}

bool School::body_fits(const glm::vec3& position, const glm::vec3& heading, float length) const {
  // The body axis, snout to tail tip (docs/conventions.md), crosses no surface and its point
  // is on the right side of each: then all of it is. The box and the sphere are convex: both
  // ends inside them is the whole axis.
  const glm::vec3 snout = position + float(kSnoutOffset) * length * heading;
  const glm::vec3 tail = position - float(1.0 - kSnoutOffset) * length * heading;
  float t = 0.0f;
  glm::vec3 normal;
  if (const TriangleMesh* m = surroundings_.obstacles.get()) {
    if (m->first_hit(snout, tail, &t, &normal) || m->contains(position)) return false;
  }
  if (const TriangleMesh* m = surroundings_.container.get()) {
    if (m->first_hit(snout, tail, &t, &normal) || !m->contains(position)) return false;
  }
  return inside_walls(snout) && inside_walls(tail);
}

bool School::inside_walls(const glm::vec3& p) const {
  const glm::dvec3 d = glm::dvec3(p) - glm::dvec3(params_.boundary_center[0], params_.boundary_center[1],
                                                  params_.boundary_center[2]);
  switch (params_.boundary) {
    case BoundaryShape::kBox:
      return std::fabs(d.x) <= params_.boundary_size[0] && std::fabs(d.y) <= params_.boundary_size[1] &&
             std::fabs(d.z) <= params_.boundary_size[2];
    case BoundaryShape::kSphere: return glm::length(d) <= params_.boundary_size[0];
    default: return true;
  }
}

std::string School::misplaced(const float* positions, const TriangleMesh* obstacles,
                              const TriangleMesh* container) const {
  for (int i = 0; i < count(); ++i) {
    const glm::vec3 p(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
    const char* where = obstacles && obstacles->contains(p)    ? "inside an obstacle"
                        : container && !container->contains(p) ? "outside the container"
                        : !inside_walls(p)                     ? "outside the boundary's box or sphere"
                                                               : nullptr;
    if (where) {
      return "fish " + std::to_string(i) + " at (" + number_text(p.x) + ", " + number_text(p.y) + ", " +
             number_text(p.z) + ") m would be " + where;
    }
  }
  return "";
}

std::string School::spawn_surroundings() const {
  const bool container = surroundings_.container || params_.boundary != BoundaryShape::kNone;
  if (container && surroundings_.obstacles) return "inside the container and clear of the obstacles";
  return container ? "inside the container" : "clear of the obstacles";
}

std::string School::no_lattice_room(int placed, const SpawnLattice& lattice) const {
  const int n = params_.count;
  const std::string fish = " fish of " + number_text(params_.body_length) + " m";
  const bool meshes = surroundings_.obstacles || surroundings_.container;
  const std::string spacing = " at the spawn spacing (" + metres(lattice.across) + " apart, " + metres(lattice.along) +
                              " along their heading, bodies inside" +
                              (meshes ? ", half a body length from every surface)" : ")");
  const std::string within = " within " + metres(lattice.max_half * lattice.across) + " of spawn_center";
  const glm::vec3 centre(params_.spawn_center[0], params_.spawn_center[1], params_.spawn_center[2]);
  const bool container = surroundings_.container || params_.boundary != BoundaryShape::kNone;
  const bool centre_inside = inside_walls(centre) && (!surroundings_.container || surroundings_.container->contains(centre));
  if (container && !centre_inside) {
    return "spawn_center (" + number_text(params_.spawn_center[0]) + ", " + number_text(params_.spawn_center[1]) +
           ", " + number_text(params_.spawn_center[2]) + ") is outside the container: only " + std::to_string(placed) +
           " of the " + std::to_string(n) + fish + " find room " + spawn_surroundings() + within + spacing +
           ": move spawn_center into it";
  }
  if (container) {
    const std::string what = surroundings_.obstacles ? "the container, less the obstacles," : "the container";
    return what + " has room for about " + std::to_string(placed) + fish + spacing + ", not " + std::to_string(n) +
           ": make it larger or the school smaller";
  }
  return "only " + std::to_string(placed) + " of the " + std::to_string(n) + fish + " find room " +
         spawn_surroundings() + within + spacing + ": move spawn_center, or make the school smaller";
}

std::string School::no_scatter_room(int fish) const {
  return "fish " + std::to_string(fish) + " of " + std::to_string(params_.count) + " found no room " +
         spawn_surroundings() + " within spawn_radius " + number_text(params_.spawn_radius) + " m of spawn_center in " +
         std::to_string(kScatterDraws) + " draws: make spawn_radius smaller, or 0 to spawn the school on a lattice "
         "sized for it";
}

}  // namespace shoal
