// A school of fish: its state, how it is spawned, and the step that advances it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "coefficients.h"
#include "motion.h"
#include "neighbour_lists.h"
#include "params.h"
#include "steering.h"
#include "surroundings.h"
#include "swim_wave.h"
#include "thread_pool.h"
#include "uniform_grid.h"

namespace shoal {

/// Per-fish steering requests, for inspection and for testing against a reference.
struct SteeringBreakdown {
  std::vector<SteeringRequests> requests;
  std::vector<glm::vec3> allocated;  // m/s^2
};

/// The longest single call to School::step (s).
constexpr double kMaxStep = 60.0;

/// std::invalid_argument naming fps unless it is in [1/60, 1000] frames a second: a frame is
/// one step, of at most kMaxStep.
void require_frame_rate(double fps);

class School {
 public:
  /// Validates `params` (std::invalid_argument naming the parameter) and spawns the school.
  /// threads <= 0: one per CPU the process may run on (usable_cpus). The trajectory does not depend on it.
  /// Fish spawn outside `obstacles` and inside `container` (either may be null) and the box or
  /// sphere of the parameters, each with its whole body; std::invalid_argument, saying how many
  /// fish there is room for, if the school does not fit.
  explicit School(const SchoolParams& params, int threads = 0,
                  std::shared_ptr<const TriangleMesh> obstacles = nullptr,
                  std::shared_ptr<const TriangleMesh> container = nullptr);

  /// Advances by dt seconds (finite, > 0, at most 60), split into substeps of at most
  /// max_substep.
  void step(double dt_s);
  /// Advances by `frames` frames at `fps` frames a second (require_frame_rate).
  void advance(int frames, double fps);

  int count() const { return static_cast<int>(state_.size()); }
  /// Threads it steps on.
  int threads() const;
  double time() const { return time_s_; }
  std::uint64_t substeps_taken() const { return substep_; }
  const SchoolParams& params() const { return params_; }
  /// The school's threat level in [0, 1] (surroundings.h): 1 while a fish senses a predator,
  /// then decaying with threat_memory; it compacts the school (threat_compaction, threat_cohesion).
  float threat() const { return threat_; }

  // Bulk outputs into caller-owned float32 buffers, fish in index order.
  void write_positions(float* out_xyz) const;         // N x 3, m
  void write_velocities(float* out_xyz) const;        // N x 3, m/s
  void write_orientations(float* out_wxyz) const;     // N x 4, unit quaternions w, x, y, z
  void write_bone_angles(float* out_angles) const;    // N x 10, rad
  void write_bone_lengths(float* out_lengths) const;  // N x 10, m
  void write_tail_beat_frequency(float* out_hz) const;  // N
  void write_body_lengths(float* out_m) const;          // N
  void write_phases(float* out_rad) const;              // N
  void write_swimming_numbers(float* out) const;        // N
  void write_yaw_rates(float* out_rad_s) const;         // N, smoothed, positive = left
  void write_turning_round(float* out) const;           // N, +1 / -1 turning round left / right, else 0
  void write_wander_rates(float* out) const;            // N x 2, rad/s, the random turn rate, left and up
  void write_sensed(float* out) const;                  // N, neighbours within perception range in the last substep

  /// Replaces positions (m) and velocities (m/s; speed along the direction, which becomes the
  /// heading; the next substep brings both within max_speed and the pitch limit). Throws
  /// std::invalid_argument on non-finite values, a zero velocity, one over kMaxSpeed, or a
  /// position inside an obstacle or outside the container, the box or the sphere.
  void set_state(const float* positions_xyz, const float* velocities_xyz);
  /// Replaces the tail-beat phases (rad, any finite value; wrapped to [0, 2 pi)).
  void set_phases(const float* phases_rad);

  /// Obstacles the fish stay outside of, and a closed mesh they stay inside (null: none).
  /// Either throws std::invalid_argument, changing nothing, if a fish's position would then
  /// lie inside an obstacle or outside the container.
  void set_obstacles(std::shared_ptr<const TriangleMesh> mesh) {
    set_meshes(std::move(mesh), surroundings_.container, "obstacles");
  }
  void set_container(std::shared_ptr<const TriangleMesh> mesh) {
    set_meshes(surroundings_.obstacles, std::move(mesh), "container");
  }
  /// The predators now; between calls each moves on at its velocity.
  void set_predators(std::vector<Predator> predators) { surroundings_.predators = std::move(predators); }
  /// The school's target point or path (no points: none).
  void set_goal(Goal goal) { goal_ = std::move(goal); }
  const Surroundings& surroundings() const { return surroundings_; }

  /// The steering each fish would ask for and get in the current state.
  SteeringBreakdown steering() const;

  /// Indices of the fish within `radius` (m) of fish i, found through the grid of the current
  /// positions, sorted ascending.
  std::vector<int> neighbours(int i, double radius_m) const;

  /// How many times the goal's navigation field has been swept (navigation_field.h): once when
  /// first needed, again whenever the target has moved more than a cell since the last sweep or
  /// the lattice was laid out anew. 0 for a school without meshes or without a goal.
  std::uint64_t navigation_field_rebuilds() const { return field_rebuilds_; }
  /// The goal's navigation field as it stands (laid_out() false if none).
  const NavigationField& navigation_field() const { return field_; }

  /// How many times the step has rebuilt its grid and neighbour lists, and how many substeps
  /// it sensed the fish from a grid alone because lists would have been short-lived
  /// (neighbour_lists.h).
  std::uint64_t neighbour_list_rebuilds() const { return lists_.rebuilds(); }
  /// Testing: the neighbour lists as the last rebuild left them (NeighbourLists::contents).
  NeighbourLists::Contents neighbour_list_contents() const { return lists_.contents(); }
  std::uint64_t neighbour_grid_substeps() const { return lists_.scanned_substeps(); }

  /// The per-bone amplitude (rad) and delay (rad) of the wave at full amplitude.
  const WaveShape& wave_shape() const { return wave_; }

 private:
  // The spawn (school_spawn.cpp). A site of its lattice: (i, j, k) steps from spawn_center,
  // r2 = i^2 + j^2 + k^2, index its place in the order of (i, j, k).
  struct SpawnSite { long long r2; int index; int i, j, k; };
  // The lattice's sites nearest first, the steps (m) across and along the heading, and the
  // next site to try; it grows from half steps to max_half as sites run out.
  struct SpawnLattice {
    std::vector<SpawnSite> sites;
    double across = 0.0, along = 0.0;
    int half = 0, max_half = 0;
    std::size_t next = 0;
  };
  void spawn();
  void size_state(int n);
  void draw_traits();
  glm::vec3 spawn_heading(int i) const;
  // The sites of a cube of half steps to each side, nearest the centre first (ties by index).
  // Those within half steps of the centre are the same sites in the same order in any larger
  // cube, so the lattice can grow under the fish placed so far.
  static std::vector<SpawnSite> lattice_sites(int half);
  // Fish i's place (m) on the next site that is clear and where its body fits, or on a draw
  // in the spawn sphere; false if there is none.
  bool lattice_place(int i, const glm::vec3& heading, SpawnLattice* lattice, glm::vec3* out_position) const;
  bool scatter_place(int i, const glm::vec3& heading, glm::vec3* out_position) const;
  // Whether a site has half a body length of clearance from every mesh and lies on the right
  // side of each and inside the box or sphere; whether the body axis of a fish of `length` m
  // at `position` lies all on the right side of every surface.
  bool spawn_site_clear(const glm::vec3& p) const;
  bool body_fits(const glm::vec3& position, const glm::vec3& heading, float length) const;
  bool inside_walls(const glm::vec3& p) const;  // inside the box or sphere (true without one)
  // What is wrong with the first of the fish's positions (m, xyz, count() of them, in the
  // caller's order) inside an obstacle, outside the container or outside the box or sphere,
  // with these meshes; empty if none is.
  std::string misplaced(const float* positions_xyz, const TriangleMesh* obstacles, const TriangleMesh* container) const;
  // Both meshes at once, or std::invalid_argument beginning `what`, changing nothing, if a fish
  // would be on the wrong side of either.
  void set_meshes(std::shared_ptr<const TriangleMesh> obstacles, std::shared_ptr<const TriangleMesh> container,
                  const char* what);
  bool meshes_or_walls() const {
    return surroundings_.obstacles || surroundings_.container || params_.boundary != BoundaryShape::kNone;
  }
  // What a failed spawn says: where the fish were to go, and how many found room.
  std::string spawn_surroundings() const;
  std::string no_lattice_room(int placed, const SpawnLattice& lattice) const;
  std::string no_scatter_room(int fish) const;
  // The steering of the first `count` fish of `block`, set and padded, fish[lane] their
  // indices: the school's requests, the scene's, and the allocation (motion_block.h).
  void steer_block(MotionBlock* block, int count, const int* fish, const Surroundings& around) const;
  // Sets lane `lane` of `block` for fish i, whose senses the neighbour kernel has written into
  // the block: its state (unless `state` is false: Kernels::load_state has), its traits and
  // random turn's stream key, and the radius inside which the centring force leaves it alone
  // (centring_slack).
  void set_lane(MotionBlock* block, int lane, int i, const SchoolExtent& school, const Surroundings& around,
                bool state = true) const;
  // The radius (m) inside which the centring force leaves a fish at `position`, which sees
  // `visible` neighbours, alone: the school's, or infinite if an obstacle hides the centroid
  // from a fish with neighbours.
  static float centring_slack(const glm::vec3& position, int visible, const SchoolExtent& school,
                              const Surroundings& around);
  // One substep, from the fish's mean position now (m).
  void substep(float dt, const glm::dvec3& mean);
  // Puts the fish in the order the lists have just sorted them into (slot -> stored fish),
  // so that the step reads and writes each fish's state in turn.
  void renumber(const std::vector<int>& order);
  // A fresh grid and snapshot of the positions now, for queries from outside the step.
  void build_probe(float cell_size) const;
  // The mean of the fish's positions (m), and the school's centre and size from it.
  glm::dvec3 mean_position() const;
  // std::runtime_error if the school's centre (m) could pass kMaxSchoolCentre on an axis
  // by moving `reach` (m) more.
  void require_within_range(const glm::dvec3& centre, double reach) const;
  // Whether the fish's moves are kept clear of something (obstacles, a container, predators):
  // then each substep's constrain_move, from where the fish were when step() began.
  bool moves_constrained() const {
    return surroundings_.obstacles || surroundings_.container || !surroundings_.predators.empty();
  }
  SchoolExtent extent(const glm::dvec3& mean_position) const;
  // The goal's direction from the school's centre, and how far ahead fish look along it (m).
  glm::vec3 goal_heading(const glm::vec3& centre, float* reach_m, glm::vec3* target_m) const;
  // The navigation field for a goal at `target` (m) from a school centred at `centre` (m): laid
  // out anew if the meshes changed or either point left the lattice, swept anew if the target
  // moved more than a cell. Null if the school has no meshes.
  const NavigationField* navigation_for(const glm::vec3& target, const glm::vec3& centre) const;
  void lay_out_field(const glm::vec3& target) const;

  SchoolParams params_;
  Coefficients c_;      // what the school steers by now: calm_ under the threat level
  Coefficients calm_;   // what params_ give, with no threat
  float threat_ = 0.0f;
  WaveShape wave_;
  // The fish are stored in the neighbour lists' slot order, renumbered at each rebuild, so the
  // step reads and writes them in turn, not scattered over a state too big for the caches (one
  // thread, 100,000 fish: 430 -> 401 ns a fish-step); fish_[k] is the fish stored at k,
  // stored_[i] where fish i is. Everything outside the school, and every random stream, goes
  // by the fish's own index.
  std::vector<int> fish_, stored_;
  std::vector<FishTraits> traits_;
  std::vector<Kinematics> state_;
  std::vector<Kinematics> next_;
  std::vector<glm::vec3> step_start_;  // m, each fish's position when step() began (if moves_constrained())
  std::vector<std::uint64_t> wander_keys_;  // each fish's heading-noise stream key (random.h)
  // Room for renumbering without allocating (next_ serves for the state).
  std::vector<int> spare_fish_;
  std::vector<FishTraits> spare_traits_;
  std::vector<glm::vec3> spare_start_;
  std::vector<std::uint64_t> spare_keys_;
  float max_length_ = 0.0f;
  float mean_length_ = 0.0f;
  double time_s_ = 0.0;
  std::uint64_t substep_ = 0;
  NeighbourLists lists_;                       // what the step senses through
  std::vector<float> sensed_;                  // per slot of lists_: how many each fish sensed, the last substep
  mutable std::vector<glm::dvec3> block_sums_;  // mean_position()'s, per block of fish
  mutable UniformGrid probe_grid_;             // for steering() and neighbours(): never the step's
  mutable Snapshot probe_snapshot_;
  Surroundings surroundings_;
  Goal goal_;
  // The goal's navigation field: a cache of the meshes, the goal and the school, refreshed in
  // the serial part of a substep (and by steering()), read by every fish.
  mutable NavigationField field_;
  mutable bool field_stale_ = true;   // the meshes changed: lay the lattice out again
  mutable bool field_swept_ = false;  // a sweep since the last lay-out (successful or not)
  mutable std::uint64_t field_rebuilds_ = 0;
  std::unique_ptr<ThreadPool> pool_;
};

}  // namespace shoal
