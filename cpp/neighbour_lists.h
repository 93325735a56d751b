// Verlet neighbour lists: who each fish may sense, found through the grid once every few
// substeps instead of every substep.
//
// Verlet (1967), as molecular dynamics codes do it, with a skin of each fish's own: fish i's list
// holds every fish j within its perception radius R_i plus s_i + s_j at the rebuild. What a list
// needs is that pair distances have changed by less than s_i + s_j, and a distance changes by
// the two fish's moves relative to each other, not by where the school as a whole has gone:
// with m_i fish i's move since the rebuild and c any one vector for all fish,
// d_then <= d_now + |m_i - m_j| <= d_now + |m_i - c| + |m_j - c|. So the test is each fish's move
// less c, the school's mean move: while every |m_i - c| is under s_i, two fish within perception
// range now were within R_i + s_i + s_j then, the list holds them, and the kernel's distance test
// over the list finds exactly the fish a scan of the grid would. A school swims together, so a
// fish's move less the school's is a fraction of its move (at 10,000 fish the median is a
// quarter), and the skin is a fixed margin plus the distance its velocity less the school's mean
// velocity covers in a set time: stragglers and fish breaking away get wide skins, the fish
// swimming with the school narrow ones. When some fish has gone further than its skin the grid
// is rebuilt (counting sort, the fish data reordered into cell order) and the lists with it.
// Between rebuilds the fish keep their slots, and the snapshot is refreshed in that order. The
// school stores its fish in slot order too, renumbering them after each rebuild
// (adopt_slot_order), so the order is the identity between rebuilds and every per-fish array is
// read in turn.
//
// Lists that last only a substep or two (a predator through the school, fish bursting off) cost
// more to rebuild than a grid without skins, built and scanned every substep: then the grid is
// scanned instead, the skins still set and the rebuild test still run, until lists would last
// again (kListsShortLived, kListsLastAgain). The fish keep their numbering while the grid is
// scanned, and the grid's order of them is the slot order.
//
// Determinism: the rebuild test is over all fish, and a list depends on the state at its rebuild
// alone, so results do not depend on the thread count; only the order of a fish's neighbours in
// its list (the grid's row order at the rebuild) can differ from a fresh scan, which changes sums
// by rounding, never which fish are sensed.
#pragma once

#include <cstdint>
#include <vector>

#include "coefficients.h"
#include "motion.h"
#include "neighbour_kernel.h"
#include "steering.h"
#include "thread_pool.h"
#include "uniform_grid.h"

namespace shoal {

/// Writes the fish's state into `snapshot` in the grid's sorted order (`order`: slot -> fish),
/// over the pool's threads.
void fill_snapshot(const std::vector<int>& order, const std::vector<Kinematics>& state,
                   const std::vector<FishTraits>& traits, Snapshot* snapshot, ThreadPool& pool);

/// How wide each fish's skin is: base + t x |its velocity - the school's mean velocity| at the
/// rebuild, at most `most`, where t is `time` when the root mean square of those velocity
/// differences is `typical` and goes as one over its square root (neighbour_lists.cpp).
struct SkinRule {
  float base = 0.0f;     // m
  float time = 0.0f;     // s
  float typical = 1.0f;  // m/s
  float most = 0.0f;     // m
  bool operator!=(const SkinRule& o) const {
    return base != o.base || time != o.time || typical != o.typical || most != o.most;
  }
};

/// While lists last this few substeps or fewer, twice running, rebuilding them costs more than
/// scanning a grid without skins each substep does: the fish are sensed from such a grid until
/// lists built by the same rule would have lasted kListsLastAgain substeps (neighbour_lists.cpp).
constexpr int kListsShortLived = 2;
constexpr int kListsLastAgain = 3;

/// Whether a list rebuild scans round each fish as far as the widest skin near it (default
/// true) or as the school's widest (false: for tests that the bound changes no list).
void set_nearby_skin_bound(bool enabled);

class NeighbourLists {
 public:
  /// Makes the lists valid for the fish's positions now: rebuilds the grid and the lists if
  /// they were never built, were invalidated, the rule changed, or some fish has moved more
  /// than its skin since, less the school's mean move; otherwise refreshes the snapshot.
  /// While lists would be short-lived (kListsShortLived) it builds a grid without skins instead,
  /// every substep, and view() is empty: the kernel scans the grid. `skin` sets each fish's
  /// margin past its perception radius (c.perception_radius times its length); `mean_position`
  /// (m) is the mean of the fish's positions now, which the school has summed. Returns true if it
  /// rebuilt the lists (the caller renumbers its fish into slot order, adopt_slot_order); while
  /// scanning, false, and order() is the grid's order of the fish as they are numbered.
  bool update(const std::vector<Kinematics>& state, const std::vector<FishTraits>& traits, float max_length,
              const SkinRule& skin, const Coefficients& c, const glm::dvec3& mean_position, ThreadPool& pool);
  /// After a rebuild, the caller has put its fish in slot order (fish s is the one in slot s):
  /// order() becomes the identity, and the lists go on with the fish so numbered.
  void adopt_slot_order(ThreadPool& pool);
  /// The next update rebuilds (after fish were moved from outside the step).
  void invalidate() { valid_ = false; }

  /// Slot -> fish index, the snapshot in slot order, and the lists, for sense_neighbours.
  const std::vector<int>& order() const { return grid_.order(); }
  const Snapshot& snapshot() const { return snapshot_; }
  const UniformGrid& grid() const { return grid_; }
  NeighbourListView view() const;

  /// Testing: the lists of the last rebuild slot by slot (slots, in list order), the positions
  /// (m, x y z by slot) and skins (m) they were built from, each slot's length (m) and the widest
  /// skin its scan allowed for (m); no lists while the grid is scanned.
  struct Contents {
    std::vector<std::vector<int>> lists;
    std::vector<float> positions, skins, lengths, nearby_skins;
  };
  Contents contents() const;

  /// How many times the lists have been built, and how many substeps sensed from the grid instead.
  std::uint64_t rebuilds() const { return rebuilds_; }
  std::uint64_t scanned_substeps() const { return scanned_; }

 private:
  /// Whether some fish's move since the rebuild, less `drift` (m, the same for all), is longer
  /// than its skin.
  bool moved_beyond_skin(const std::vector<Kinematics>& state, const glm::vec3& drift, ThreadPool& pool) const;
  void rebuild(const std::vector<Kinematics>& state, const std::vector<FishTraits>& traits, float max_length,
               const Coefficients& c, const glm::dvec3& mean_position, ThreadPool& pool);
  /// The grid alone, cells as wide as the longest perception radius, and the snapshot in its order.
  void scan(const std::vector<Kinematics>& state, const std::vector<FishTraits>& traits, float max_length,
            const Coefficients& c, ThreadPool& pool);
  /// Takes the fish's positions, their mean (m) and their skins now as those the rebuild test is
  /// against; returns the mean skin (m).
  float set_reference(const std::vector<Kinematics>& state, const glm::dvec3& mean_position, ThreadPool& pool);
  /// Each fish's skin by the rule, and the widest; returns the mean (m).
  float set_skins(const std::vector<Kinematics>& state, ThreadPool& pool);
  /// Each slot's bound on the skins of the fish its list may hold, those within `reach` (m,
  /// R_max + 2 s_max) of it: the widest skin of the boxes of cells that reach spans round its own.
  void set_nearby_skins(float reach);
  void build_block(int block, const Coefficients& c);

  UniformGrid grid_;
  Snapshot snapshot_;
  std::vector<std::vector<int>> blocks_;  // per kListBlock slots: their lists, end to end, padded
  std::vector<const int*> block_data_;
  std::vector<int> begin_, size_;        // per slot
  std::vector<glm::vec3> built_at_;     // per fish, m: its position at the last rebuild
  glm::dvec3 built_mean_{0.0};          // m, the mean of those
  std::vector<float> skin_;             // per fish, m: its skin at the last rebuild
  std::vector<float> slot_skin_;        // the same in slot order, padded for the kernel
  std::vector<float> nearby_skin_;      // per slot, m: the widest skin of a fish its list may hold
  std::vector<float> box_skin_, line_skin_;  // set_nearby_skins' scratch
  float max_skin_ = 0.0f;               // m
  std::vector<glm::dvec3> vector_sums_;  // set_skins' scratch for ordered_sum
  std::vector<double> scalar_sums_;
  SkinRule rule_;
  bool valid_ = false;
  bool scanning_ = false;    // sensing from the grid: the lists would be short-lived
  int served_ = 0;           // substeps the lists (built, or only tested while scanning) have served
  int short_runs_ = 0;       // lists in a row that served kListsShortLived substeps or fewer
  std::uint64_t rebuilds_ = 0;
  std::uint64_t scanned_ = 0;
};

}  // namespace shoal
