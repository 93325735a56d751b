#include "school.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "number_text.h"
#include "random.h"
#include "simd_path.h"

namespace shoal {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Each fish's neighbour-list skin past its perception radius (neighbour_lists.h): a margin in
// lengths of the longest fish plus the distance its velocity less the school's mean velocity covers
// in kListSkinTime, in a school whose velocity differences have a root mean square of
// kListSkinTypical (the time goes as one over the square root of it: neighbour_lists.cpp derives
// why). Wider lists are longer to read every substep; narrower ones are rebuilt more often. Counted
// at 10,000 fish over 300 substeps (as bench/instructions.py counts): a rebuild every 8 substeps
// and 2594 instructions a fish-step, against every 5 and 2745 with skins set by each fish's speed
// alone (base 0.05 L, time 0.05 s) and the test on its whole move. Over 120 substeps base
// 0.05 - 0.07 L and time 0.08 - 0.15 s were within 1 % of each other.
constexpr float kListSkinBase = 0.05f;    // L
constexpr float kListSkinTime = 0.1f;     // s
constexpr float kListSkinTypical = 0.8f;  // L/s, a default school's rms velocity difference

}  // namespace

namespace {
const SchoolParams& validated(const SchoolParams& params) {
  validate(params);
  return params;
}
}  // namespace

School::School(const SchoolParams& params, int threads, std::shared_ptr<const TriangleMesh> obstacles,
               std::shared_ptr<const TriangleMesh> container)
    : params_(validated(params)),
      c_(make_coefficients(params)),
      calm_(c_),
      wave_(make_wave_shape(params.tail_amplitude, params.wavelength)),
      pool_(std::make_unique<ThreadPool>(threads)) {
  surroundings_.obstacles = std::move(obstacles);
  surroundings_.container = std::move(container);
  spawn();
}

void School::build_probe(float cell_size) const {
  static_assert(offsetof(Kinematics, position) == 0 && sizeof(Kinematics) % sizeof(float) == 0,
                "the grid reads positions straight out of the state");
  probe_grid_.build(&state_[0].position.x, int(sizeof(Kinematics) / sizeof(float)), count(), cell_size, 1,
                    pool_.get());
  fill_snapshot(probe_grid_.order(), state_, traits_, &probe_snapshot_, *pool_);
}

glm::dvec3 School::mean_position() const {
  // Summed in double over the threads in the order the fish are stored (set by the list
  // rebuilds, never by the threads): the same centre whatever the thread count.
  const glm::dvec3 sum =
      ordered_sum(*pool_, count(), &block_sums_, [&](int i) { return glm::dvec3(state_[i].position); });
  return sum / double(count());
}

SchoolExtent School::extent(const glm::dvec3& mean_position) const {
  SchoolExtent e;
  e.centre = glm::vec3(mean_position);
  // The radius of a ball holding N fish, each in a cube of side the optimal distance.
  // The centring force is slack within centring_slack of it.
  e.radius = float(params_.centring_slack * params_.optimal_distance * mean_length_ * std::cbrt(3.0 * count() / (4.0 * kPi)));
  e.radius *= 1.0f - c_.threat_compaction * threat_;  // at the optimal distance under threat
  return e;
}

float School::centring_slack(const glm::vec3& position, int visible, const SchoolExtent& school,
                             const Surroundings& around) {
  // The centring force g pulls toward the centroid in a straight line; a school split by an
  // obstacle has its centroid in or behind the obstacle, and g then holds each part against
  // the wall between them (measured: in the U cove, half a school pinned to the cove's inside
  // wall by its pull toward the other half outside). A fish that cannot see the centroid past
  // an obstacle is let go by g, as if it were inside the slack radius; the schooling springs
  // toward the neighbours it sees still hold it to them. A fish that sees none keeps g: it is
  // lost, and g is what brings it back (along the wall, by collide and slide); without it a
  // straggler left behind the cove when the school had arrived swam off for good. One ray, and
  // only for a fish that g pulls at all (outside the slack radius) in a school among obstacles.
  if (!around.obstacles || visible == 0) return school.radius;
  const glm::vec3 inward = school.centre - position;
  if (!(glm::dot(inward, inward) > school.radius * school.radius)) return school.radius;
  float t = 0.0f;
  glm::vec3 normal;
  if (!around.obstacles->first_hit(position, school.centre, &t, &normal)) return school.radius;
  return std::numeric_limits<float>::infinity();
}

void School::set_lane(MotionBlock* block, int lane, int i, const SchoolExtent& school, const Surroundings& around,
                      bool state) const {
  if (state) block->set_state(lane, state_[i]);
  block->set_fish(lane, traits_[i], wander_keys_[i]);
  block->centring_slack[lane] = centring_slack(state_[i].position, int(block->visible[lane]), school, around);
}

void School::steer_block(MotionBlock* block, int count, const int* fish, const Surroundings& around) const {
  const Kernels& k = kernels();
  k.steer(block, count, c_);
  // Only what the scene has: most schools have no meshes, predators or goal.
  const bool meshes = around.obstacles || around.container;
  const bool predators = !around.predators.empty();
  const bool seeking = around.goal_direction != glm::vec3(0.0f);
  if (meshes || predators || seeking) {
    for (int lane = 0; lane < count; ++lane) {
      const Kinematics& now = state_[fish[lane]];
      const float length = traits_[fish[lane]].length;
      const FishView view{now.position, now.heading, now.speed, length, c_.cruise_speed * length};
      const GoalWay way = seeking ? goal_way(view, around) : GoalWay{};
      glm::vec3 push(0.0f), away(0.0f), toward(0.0f);
      if (meshes) push = mesh_push(view, around, c_, way.routed ? way.way : glm::vec3(0.0f));
      float weight = 0.0f;
      if (predators) away = flee(view, around, c_, &block->fast_start[lane], &weight);
      block->escape_budget[lane] = weight * c_.escape_acceleration;
      if (seeking) toward = seek_goal(view, way.way, c_);
      if (predators) {
        float(*pull)[MotionBlock::kLanes] = block->request[MotionBlock::kSchooling];
        const glm::vec3 kept =
            short_of_predators(view, around, c_, glm::vec3(pull[0][lane], pull[1][lane], pull[2][lane]));
        for (int a = 0; a < 3; ++a) pull[a][lane] = kept[a];
      }
      float(*request)[3][MotionBlock::kLanes] = block->request;  // flee and goal: zero from the kernel
      for (int a = 0; a < 3; ++a) {
        if (meshes) request[MotionBlock::kBoundary][a][lane] += push[a];
        if (predators) request[MotionBlock::kFlee][a][lane] = away[a];
        if (seeking) request[MotionBlock::kGoal][a][lane] = toward[a];
      }
    }
  }
  k.allocate(block, count, c_.max_acceleration);
}

glm::vec3 School::goal_heading(const glm::vec3& centre, float* reach, glm::vec3* target) const {
  *target = glm::vec3(0.0f);
  const glm::vec3 direction = goal_direction(goal_, centre, mean_length_, c_, target);
  // Fish look for obstacles as far as the target, and at least goal_lookahead.
  *reach = std::max(glm::length(*target - centre), c_.goal_lookahead * mean_length_);
  return direction;
}

void School::lay_out_field(const glm::vec3& target) const {
  // Over the meshes, the target and every fish, and a margin of four cells past the clearance,
  // so that the way round the outside of an obstacle is in the lattice.
  const float cell = float(params_.nav_cell_size) * mean_length_;
  glm::vec3 lo = target, hi = target;
  for (const TriangleMesh* mesh : {surroundings_.obstacles.get(), surroundings_.container.get()}) {
    if (mesh == nullptr || mesh->empty()) continue;
    lo = glm::min(lo, mesh->bounds_min());
    hi = glm::max(hi, mesh->bounds_max());
  }
  for (const Kinematics& k : state_) {
    lo = glm::min(lo, k.position);
    hi = glm::max(hi, k.position);
  }
  const float margin = 5.0f * cell;
  field_.lay_out(lo - margin, hi + margin, cell, surroundings_.obstacles, surroundings_.container);
  field_stale_ = false;
  field_swept_ = false;
}

const NavigationField* School::navigation_for(const glm::vec3& target, const glm::vec3& centre) const {
  if (!surroundings_.obstacles && !surroundings_.container) return nullptr;
  if (field_stale_ || !field_.covers(target) || !field_.covers(centre)) lay_out_field(target);
  // The target moves along a path goal: a new sweep only once it has moved a cell, which is as
  // far as the field can tell two targets apart.
  if (!field_swept_ || glm::length(target - field_.target()) > field_.cell_size()) {
    field_.sweep(target, float(params_.max_pitch));
    field_swept_ = true;
    ++field_rebuilds_;
  }
  return field_.swept() ? &field_ : nullptr;
}

void School::renumber(const std::vector<int>& order) {
  pool_->parallel_for(count(), [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const int from = order[k];
      next_[k] = state_[from];
      spare_traits_[k] = traits_[from];
      spare_start_[k] = step_start_[from];
      spare_keys_[k] = wander_keys_[from];
      spare_fish_[k] = fish_[from];
      stored_[fish_[from]] = k;
    }
  }, kStreamingGrain);
  state_.swap(next_);
  traits_.swap(spare_traits_);
  step_start_.swap(spare_start_);
  wander_keys_.swap(spare_keys_);
  fish_.swap(spare_fish_);
}

void School::substep(float dt, const glm::dvec3& mean) {
  // One sum of the positions for both: the lists' test takes the school's mean move out, and
  // the centring force pulls toward the centre (renumbering the fish moves none of them).
  // Predators move first: fish steer by, and keep clear of, where they are at the step's end.
  for (Predator& p : surroundings_.predators) p.position += dt * p.velocity;
  // The threat level, from where the fish are and the predators now are; the school steers
  // this substep by its coefficients at that level.
  bool sensed = false;
  for (int i = 0; i < count() && !sensed && !surroundings_.predators.empty(); ++i) {
    sensed = senses_predator(state_[i].position, traits_[i].length, surroundings_, calm_);
  }
  threat_ = next_threat(threat_, sensed, dt, calm_);
  c_ = under_threat(calm_, threat_);
  if (lists_.update(state_, traits_, max_length_,
                    SkinRule{kListSkinBase * max_length_, kListSkinTime, kListSkinTypical * mean_length_,
                             c_.perception_radius * max_length_}, c_,
                    mean, *pool_)) {
    renumber(lists_.order());
    lists_.adopt_slot_order(*pool_);
  }
  sensed_.resize(count());
  const SchoolExtent school = extent(mean);
  glm::vec3 target;
  surroundings_.goal_direction = goal_heading(school.centre, &surroundings_.goal_reach, &target);
  const bool seeking = surroundings_.goal_direction != glm::vec3(0.0f);
  surroundings_.field = seeking ? navigation_for(target, school.centre) : nullptr;
  const float smoothing = c_.turn_smoothing > 0.0f ? 1.0f - std::exp(-dt / c_.turn_smoothing) : 1.0f;
  const std::uint64_t counter = 4 * substep_;
  const bool wander = c_.wander > 0.0f;
  const bool persistent = wander && c_.wander_time > 0.0f;  // the turn's mean has a part of its own
  const bool constrained = moves_constrained();
  // Slot -> fish: the identity while the lists last (the fish are stored in slot order), the
  // grid's order while the lists' update scans it instead (neighbour_lists.h).
  const std::vector<int>& order = lists_.order();
  const Kernels& k = kernels();
  pool_->parallel_for(count(), [&](int begin, int end) {
    MotionBlock block;
    for (int a = 0; a < 3; ++a) block.centre[a] = school.centre[a];
    block.set_noise(wander ? (persistent ? 2 : 1) : 0, counter);
    float* const senses = block.senses();
    for (int s0 = begin; s0 < end; s0 += MotionBlock::kLanes) {
      const int n = std::min(MotionBlock::kLanes, end - s0);
      sense_neighbours(lists_.snapshot(), lists_.grid(), c_, s0, s0 + n, senses, lists_.view());
      // Fish s0 .. s0 + n - 1 in turn, as between rebuilds: their states are copied eight at a time.
      bool in_turn = true;
      for (int lane = 0; lane < n; ++lane) in_turn &= order[s0 + lane] == s0 + lane;
      if (in_turn) k.load_state(&block, n, &state_[s0].position.x);
      for (int lane = 0; lane < n; ++lane) {
        set_lane(&block, lane, order[s0 + lane], school, surroundings_, /*state=*/!in_turn);
        sensed_[s0 + lane] = block.sensed[lane];
      }
      block.pad(n);
      steer_block(&block, n, &order[s0], surroundings_);
      k.integrate(&block, n, dt, smoothing, c_);
      if (in_turn) k.store_state(&block, n, &next_[s0].position.x);
      for (int lane = 0; lane < n; ++lane) {
        const int i = order[s0 + lane];
        if (!in_turn) next_[i] = block.get(lane);
        if (constrained) {
          constrain_move(step_start_[i], state_[i].position, &next_[i].position, &next_[i].heading,
                         traits_[i].length, surroundings_, c_);
        }
      }
    }
  });
  std::swap(state_, next_);
  ++substep_;
}

// How far from the origin a school may swim on an axis (m). Everything the core takes lies
// within kMaxCoordinate (params.h), but a school swims on from there: up to 2^14 m float32's
// spacing is still 1 mm, a quarter of a default fish's substep; past it 2 mm, and beyond a
// school's moves round ever coarser until it stalls. So a school whose centre gets this far is
// stopped with the reason, not left to slow down unseen.
constexpr double kMaxSchoolCentre = 16384.0;

void School::require_within_range(const glm::dvec3& centre, double reach) const {
  const double limit = kMaxSchoolCentre - reach;
  if (std::fabs(centre.x) <= limit && std::fabs(centre.y) <= limit && std::fabs(centre.z) <= limit) return;
  throw std::runtime_error("the school's centre is at (" + number_text(float(centre.x)) + ", " +
                           number_text(float(centre.y)) + ", " + number_text(float(centre.z)) + ") m, and this step could take it past the " +
                           number_text(kMaxSchoolCentre) +
                           " m from the origin on an axis up to which float32 positions hold a fish's substep: "
                           "simulate it nearer the origin (MAX_COORDINATE), or for less time");
}

int School::threads() const { return pool_->size(); }

void School::step(double dt_s) {
  if (!(dt_s > 0.0 && dt_s <= kMaxStep)) {
    throw std::invalid_argument("dt must be in (0, " + number_text(kMaxStep) + "] s, got " + number_text(dt_s));
  }
  const int pieces = int(std::ceil(dt_s / params_.max_substep - 1e-9));
  const float dt = float(dt_s / pieces);
  // A step is taken whole or refused before any fish moves: refused if swimming could take the
  // centre past the range, a fish swimming at most max_speed L. (Fish moved apart move in
  // pairs, each the other's way round, and walls and predators' shells keep fish in the
  // scene, which lies within the range: the few millimetres those may add to the centre past
  // 2^14 m cost no precision worth the name, and the next step is refused.)
  const glm::dvec3 mean = mean_position();
  require_within_range(mean, double(max_length_) * params_.max_speed * dt_s);
  if (moves_constrained()) {  // what constrain_move keeps each fish's move from
    pool_->parallel_for(count(), [&](int begin, int end) {
      for (int i = begin; i < end; ++i) step_start_[i] = state_[i].position;
    }, kStreamingGrain);
  }
  for (int p = 0; p < pieces; ++p) substep(dt, p == 0 ? mean : mean_position());
  time_s_ += dt_s;
}

void require_frame_rate(double fps) {
  if (!(fps * kMaxStep >= 1.0 && fps <= 1000.0)) {  // false for NaN
    throw std::invalid_argument("fps must be in [1/60, 1000] (a frame is one step, of at most " + number_text(kMaxStep) +
                                " s), got " + number_text(fps));
  }
}

void School::advance(int frames, double fps) {
  if (frames < 0) throw std::invalid_argument("frames must be at least 0, got " + std::to_string(frames));
  require_frame_rate(fps);
  for (int f = 0; f < frames; ++f) step(1.0 / fps);
}

void School::write_positions(float* out) const {
  for (int i = 0; i < count(); ++i) {
    const Kinematics& k = state_[stored_[i]];
    for (int a = 0; a < 3; ++a) out[3 * i + a] = k.position[a];
  }
}

void School::write_velocities(float* out) const {
  for (int i = 0; i < count(); ++i) {
    const Kinematics& k = state_[stored_[i]];
    for (int a = 0; a < 3; ++a) out[3 * i + a] = k.speed * k.heading[a];
  }
}

void School::write_orientations(float* out) const {
  for (int i = 0; i < count(); ++i) {
    const Kinematics& k = state_[stored_[i]];
    const glm::quat q = body_orientation(k.heading, k.yaw_rate, c_);
    out[4 * i + 0] = q.w;
    out[4 * i + 1] = q.x;
    out[4 * i + 2] = q.y;
    out[4 * i + 3] = q.z;
  }
}

void School::write_bone_angles(float* out) const {
  // In bulk: each fish's phase, amplitude scale and bend, a block at a time, then the ten
  // bones of the whole block through the SIMD kernel.
  const WaveTable wave = make_wave_table(wave_);
  const Kernels& k = kernels();
  pool_->parallel_for(count(), [&](int begin, int end) {
    constexpr int kBlock = 256;
    float phase[kBlock], scale[kBlock], bend[kBlock];
    for (int i0 = begin; i0 < end; i0 += kBlock) {
      const int n = std::min(kBlock, end - i0);
      for (int b = 0; b < n; ++b) {
        const int stored = stored_[i0 + b];
        const WaveDrive drive = wave_drive(state_[stored], traits_[stored], c_);
        phase[b] = state_[stored].phase;
        scale[b] = drive.scale;
        bend[b] = drive.bend;
      }
      k.wave_angles(phase, scale, bend, n, wave.amplitude, wave.cos_delay, wave.sin_delay, wave.arc,
                    out + kBoneCount * std::size_t(i0));
    }
  });
}

void School::write_bone_lengths(float* out) const {
  const auto fractions = bone_length_fractions();
  for (int i = 0; i < count(); ++i) {
    for (int k = 0; k < kBoneCount; ++k) out[kBoneCount * i + k] = float(fractions[k] * traits_[stored_[i]].length);
  }
}

void School::write_tail_beat_frequency(float* out) const {
  for (int i = 0; i < count(); ++i) out[i] = tail_beat_frequency(state_[stored_[i]].speed, traits_[stored_[i]], c_);
}

void School::write_body_lengths(float* out) const {
  for (int i = 0; i < count(); ++i) out[i] = traits_[stored_[i]].length;
}

void School::write_phases(float* out) const {
  for (int i = 0; i < count(); ++i) out[i] = state_[stored_[i]].phase;
}

void School::write_swimming_numbers(float* out) const {
  for (int i = 0; i < count(); ++i) out[i] = traits_[stored_[i]].swimming_number;
}

void School::write_yaw_rates(float* out) const {
  for (int i = 0; i < count(); ++i) out[i] = state_[stored_[i]].yaw_rate;
}

void School::write_turning_round(float* out) const {
  for (int i = 0; i < count(); ++i) out[i] = state_[stored_[i]].turning_round;
}

void School::write_wander_rates(float* out) const {
  for (int i = 0; i < count(); ++i) {
    out[2 * i] = state_[stored_[i]].wander_left;
    out[2 * i + 1] = state_[stored_[i]].wander_up;
  }
}

void School::write_sensed(float* out) const {
  if (int(sensed_.size()) != count()) {  // no substep yet
    for (int i = 0; i < count(); ++i) out[i] = 0.0f;
    return;
  }
  const std::vector<int>& order = lists_.order();
  for (int s = 0; s < count(); ++s) out[fish_[order[s]]] = sensed_[s];
}

void School::set_state(const float* positions, const float* velocities) {
  const int n = count();
  for (int i = 0; i < n; ++i) validate_point("positions", positions + 3 * i, " for fish " + std::to_string(i));
  for (int i = 0; i < 3 * n; ++i) {
    if (!std::isfinite(velocities[i])) throw std::invalid_argument("velocities must be finite");
  }
  const std::string wrong = misplaced(positions, surroundings_.obstacles.get(), surroundings_.container.get());
  if (!wrong.empty()) throw std::invalid_argument("positions: " + wrong);
  // Lengths in double: finite components of 1e20 m/s square past float's range.
  const auto velocity = [&](int i) {
    return glm::dvec3(velocities[3 * i], velocities[3 * i + 1], velocities[3 * i + 2]);
  };
  for (int i = 0; i < n; ++i) {
    const double speed = glm::length(velocity(i));
    if (!(speed > 0.0)) throw std::invalid_argument("velocities must be non-zero (fish " + std::to_string(i) + ")");
    if (!(speed <= kMaxSpeed)) {
      throw std::invalid_argument("velocities must be at most " + number_text(kMaxSpeed) + " m/s, got " +
                                  number_text(speed) + " for fish " + std::to_string(i));
    }
  }
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 v = velocity(i);
    Kinematics& k = state_[stored_[i]];
    k.position = glm::vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
    k.speed = float(glm::length(v));
    k.heading = glm::vec3(v / glm::length(v));
  }
  lists_.invalidate();
}

void School::set_meshes(std::shared_ptr<const TriangleMesh> obstacles, std::shared_ptr<const TriangleMesh> container,
                        const char* what) {
  std::vector<float> here(3 * std::size_t(count()));
  write_positions(here.data());
  const std::string wrong = misplaced(here.data(), obstacles.get(), container.get());
  if (!wrong.empty()) throw std::invalid_argument(what + (": " + wrong));
  surroundings_.obstacles = std::move(obstacles);
  surroundings_.container = std::move(container);
  field_stale_ = true;
}

void School::set_phases(const float* phases) {
  const int n = count();
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(phases[i])) throw std::invalid_argument("phases must be finite");
  }
  // Wrapped in double: in float, 1e30 - 2 pi floor(1e30 / 2 pi) is no phase at all (7.6e22),
  // and the wave of it NaN.
  for (int i = 0; i < n; ++i) {
    const double wrapped = std::fmod(double(phases[i]), 2.0 * kPi);
    const float phase = float(wrapped < 0.0 ? wrapped + 2.0 * kPi : wrapped);
    state_[stored_[i]].phase = phase < float(2.0 * kPi) ? phase : 0.0f;
  }
}

SteeringBreakdown School::steering() const {
  build_probe(c_.perception_radius * max_length_);
  const SchoolExtent school = extent(mean_position());
  Surroundings around = surroundings_;
  glm::vec3 target;
  around.goal_direction = goal_heading(school.centre, &around.goal_reach, &target);
  around.field = around.goal_direction != glm::vec3(0.0f) ? navigation_for(target, school.centre) : nullptr;
  SteeringBreakdown out;
  out.requests.resize(count());
  out.allocated.resize(count());
  const std::vector<int>& order = probe_grid_.order();
  MotionBlock block;
  for (int a = 0; a < 3; ++a) block.centre[a] = school.centre[a];
  block.set_noise(0, 0);
  float* const senses = block.senses();
  for (int s0 = 0; s0 < count(); s0 += MotionBlock::kLanes) {
    const int n = std::min(MotionBlock::kLanes, count() - s0);
    sense_neighbours(probe_snapshot_, probe_grid_, c_, s0, s0 + n, senses);
    for (int lane = 0; lane < n; ++lane) set_lane(&block, lane, order[s0 + lane], school, around);  // no noise: not stepped
    block.pad(n);
    steer_block(&block, n, &order[s0], around);
    for (int lane = 0; lane < n; ++lane) {
      const int i = fish_[order[s0 + lane]];
      SteeringRequests& r = out.requests[i];
      glm::vec3* fields[MotionBlock::kRequests] = {&r.boundary, &r.flee, &r.collision, &r.alignment, &r.schooling, &r.goal};
      for (int q = 0; q < MotionBlock::kRequests; ++q) {
        for (int a = 0; a < 3; ++a) (*fields[q])[a] = block.request[q][a][lane];
      }
      for (int a = 0; a < 3; ++a) out.allocated[i][a] = block.steering[a][lane];
      r.neighbours = int(block.sensed[lane]);
    }
  }
  return out;
}

std::vector<int> School::neighbours(int i, double radius_m) const {
  if (i < 0 || i >= count()) throw std::invalid_argument("fish index " + std::to_string(i) + " out of range [0, " + std::to_string(count()) + ")");
  if (!(radius_m > 0.0 && std::isfinite(radius_m))) throw std::invalid_argument("radius must be positive and finite");
  const int stored = stored_[i];
  const glm::vec3 p = state_[stored].position;
  // A radius past the farthest fish finds them all: so it is answered, not turned into grid
  // cells whose size and squared radius overflow float (3.5e38 m found none).
  double farthest = 0.0;
  for (const Kinematics& k : state_) farthest = std::max(farthest, glm::length(glm::dvec3(k.position) - glm::dvec3(p)));
  if (radius_m >= farthest) {
    std::vector<int> all;
    for (int j = 0; j < count(); ++j) {
      if (j != i) all.push_back(j);
    }
    return all;
  }
  build_probe(float(radius_m));
  const float r2 = float(radius_m * radius_m);
  const float xyz[3] = {p.x, p.y, p.z};
  std::vector<int> found;
  const std::vector<int>& order = probe_grid_.order();
  probe_grid_.for_each_run(xyz, float(radius_m), [&](int begin, int end) {
    for (int s = begin; s < end; ++s) {
      const glm::vec3 r(probe_snapshot_.x[s] - p.x, probe_snapshot_.y[s] - p.y, probe_snapshot_.z[s] - p.z);
      if (order[s] != stored && glm::dot(r, r) <= r2) found.push_back(fish_[order[s]]);
    }
  });
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace shoal
