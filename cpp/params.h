// School parameters: one table of every coefficient, its unit, default, range and meaning.
//
// The table below is the single source of truth. The struct, its defaults, the validation and
// the Python keyword arguments (with their documentation) are all generated from it, so a
// parameter cannot exist in one place and be missing from another.
//
// Lengths written "L" are in body lengths: each fish multiplies them by its own length, so a
// school of 5 cm minnows and a school of 1 m tuna behave alike with the same numbers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace shoal {

/// Upper bound on the number of fish in one school (memory: about 300 bytes per fish).
constexpr int kMaxCount = 1000000;

// The core holds positions in float32, whose 24-bit significand spaces the numbers between
// 2^13 and 2^14 m (8,192 - 16,384 m) 2^(13 - 23) = 2^-10 m, about 1 mm, apart. A fish moves
// 0.005 - 0.02 m a substep (a default 0.2 m fish: 2 L/s for 0.01 s, 4 mm): at 10,000 m that is
// still four or more spacings, so its move keeps three quarters of its precision and the
// school swims as it does at the origin (tests/test_coordinate_range.py); at 100,000 m
// (spacing 8 mm) the same move rounds to 0 or 8 mm and the school stalls. So every position
// the core takes (the spawn and container centres, the spawn sphere, mesh vertices, goal
// points, predators, set_state) lies within this of the origin on each axis. Fish smaller or
// slower than a default one want to stay nearer.
constexpr double kMaxCoordinate = 10000.0;  // m
// The fastest velocity set_state takes (m/s): well past the fastest fish, max_speed 25 L/s of
// the longest body, 20 m x 1.3, which each substep brings any faster one down to.
constexpr double kMaxSpeed = 1000.0;

// boundary_size is three numbers whatever the shape, so the shape can change without it; the
// error a bad one gets says so.
constexpr const char* kBoundarySizeRule =
    "boundary_size must be 3 positive numbers (m): a box's half-extents, or a sphere's radius and two more, unused";

enum class BoundaryShape : int { kNone = 0, kBox = 1, kSphere = 2 };

// X(name, type, default, min, max, unit, description)
// type: INT, SEED, REAL. Ranges are closed intervals.
//
// The threat response (threat_compaction, threat_cohesion, threat_memory; docs/model.md,
// "Threat: bait balls"). Fish compact when a predator comes (minnows that detect a pike turn
// from dispersed shoals into one compact school, Magurran & Pitcher 1987) and loosen again
// after it has gone. The school's threat level T is 1 while a fish has a predator's surface
// within predator_reaction_distance and exp(-t / threat_memory) for the time t since then
// (surroundings.h); under it the optimal distance D is D (1 - threat_compaction T) and
// attraction, centring and anchoring are (1 + threat_cohesion T) times as strong
// (coefficients.h). Both responses default to 0: a school ignores the level unless asked.
// - threat_compaction, 0 - 0.8: a tight ball, radius of gyration <= 0.3 N^(1/3) L, gives each
//   fish a cube of side s <= 0.62 L (a uniform ball of N cubes of side s has radius of
//   gyration sqrt(3/5) (3 / (4 pi))^(1/3) s N^(1/3) = 0.48 s N^(1/3)); from an ordinary 0.8 L
//   that is a quarter less (0.25, the bait_ball preset). The centring's slack radius, which
//   is sized by D, shrinks with it. At most 0.8: the preferred distance keeps a fifth of itself.
// - threat_cohesion, 0 - 20: a shorter preferred distance alone does not pack a school: the
//   pulls that hold it together, and to its home point (a ball is cornered, and held where it
//   is), must also outweigh the startle of the fish nearest the predator. Measured with the
//   bait_ball preset (docs/presets.md): 9 packs it; 4 leaves it short of a tight ball.
// - threat_memory, 0.01 - 600 s: how long the school stays alarmed. 5 s by default: a ball
//   loosens within some 5 - 12 s of the predator's going. The range reaches ten minutes,
//   longer than bait balls are reported to last.
//
// nav_cell_size, 0.1 - 100 L: the cell of the goal's navigation field (navigation_field.h;
// docs/model.md, "Surroundings"). One body length by default. A gap narrower than 1.73 cells
// is closed to the field (the clearance on each side is half a cell's diagonal), one wider
// than 2.73 always open (a band of free centres a cell wide is left whatever the lattice's
// alignment): a school is routed only through gaps some bodies across. A lattice capped at
// 2^18 cells grows its cells past this over a big scene.
#define SHOAL_PARAMS(X)                                                                          \
  X(count, INT, 100, 1, kMaxCount, "fish", "number of fish in the school")                      \
  X(seed, SEED, 0, 0, 9007199254740991.0, "", "random seed: same seed, same school, bit for bit") \
  X(body_length, REAL, 0.2, 0.005, 20.0, "m", "mean body length, snout to tail tip")             \
  X(body_length_spread, REAL, 0.1, 0.0, 0.3, "fraction",                                         \
    "standard deviation of body length as a fraction of the mean (truncated at 3 sigma)")        \
  X(swimming_number, REAL, 0.7, 0.2, 1.2, "",                                                    \
    "Nagai's swimming number Sw = U / (f l): body lengths travelled per tail beat; "             \
    "carangiform fish 0.55 - 0.8")                                                               \
  X(swimming_number_spread, REAL, 0.05, 0.0, 0.3, "fraction",                                    \
    "standard deviation of each fish's Sw as a fraction of the mean (truncated at 3 sigma; "    \
    "the longest stride, Sw (1 + 3 spread), must be under the wavelength)")                      \
  X(min_tail_beat_frequency, REAL, 0.5, 0.05, 50.0, "Hz",                                        \
    "lowest tail-beat frequency: a hovering fish still beats this slowly")                       \
  X(max_tail_beat_frequency, REAL, 25.0, 0.1, 100.0, "Hz",                                       \
    "highest tail-beat frequency (muscle limit, about 25 Hz for a 20 cm fish)")                  \
  X(tail_amplitude, REAL, 0.2, 0.0, 0.4, "L",                                                    \
    "peak-to-peak sideways swing of the tail tip at cruise (Bainbridge: about 0.2 L)")           \
  X(wavelength, REAL, 1.0, 0.5, 2.0, "L", "body wavelength (carangiform 0.9 - 1.2 L)")           \
  X(cruise_speed, REAL, 2.0, 0.05, 20.0, "L/s",                                                  \
    "speed a lone fish settles at: propulsion / drag")                                           \
  X(min_speed, REAL, 0.3, 0.0, 20.0, "L/s", "slowest a fish swims")                              \
  X(max_speed, REAL, 16.0, 0.1, 25.0, "L/s",                                                    \
    "fastest a fish swims: a C-start's peak (Videler & Wardle: 13 - 19 L/s)")                    \
  X(drag, REAL, 2.0, 0.01, 100.0, "1/s",                                                         \
    "viscous drag gamma / m: speed relaxes toward cruise in 1 / drag seconds")                   \
  X(alignment, REAL, 2.0, 0.0, 100.0, "1/s",                                                     \
    "head-axis term beta: rate of turning toward the mean heading of visible neighbours")        \
  X(spacing, REAL, 4.0, 0.0, 1000.0, "1/s^2",                                                    \
    "a1: spring toward the optimal distance from the nearest neighbour")                         \
  X(attraction, REAL, 1.0, 0.0, 1000.0, "1/s^2",                                                 \
    "a2: schooling spring toward the optimal distance, averaged over visible neighbours")        \
  X(centring, REAL, 2.0, 0.0, 100.0, "1/s^2",                                                   \
    "g: pull toward the school's centre (keeps stragglers from being lost)")                      \
  X(centring_slack, REAL, 1.3, 0.0, 10.0, "",                                                  \
    "g is slack within this fraction of the radius the school fills (0: a harmonic pull)")      \
  X(anchoring, REAL, 0.0, 0.0, 100.0, "1/s^2",                                                  \
    "pull toward spawn_center, a fixed home point (a reef, a bait) the school stays round")      \
  X(avoidance, REAL, 60.0, 0.0, 10000.0, "1/s^2",                                                \
    "collision avoidance: push out of a neighbour's personal space")                              \
  X(optimal_distance, REAL, 0.7, 0.05, 10.0, "L",                                                \
    "preferred distance to neighbours (nearest-neighbour distance 0.5 - 1 L)")                   \
  X(collision_distance, REAL, 0.5, 0.01, 5.0, "L",                                               \
    "personal space: two fish push apart when their body axes come this close")                  \
  X(body_width, REAL, 0.11, 0.01, 1.0, "L",                                                      \
    "width of a fish at its widest, fins left out: fish are kept apart as bodies this wide")     \
  X(body_depth, REAL, 0.21, 0.01, 1.0, "L",                                                      \
    "depth of a fish, back to belly, fins left out: fish are kept apart as bodies this deep")    \
  X(perception_radius, REAL, 1.5, 0.1, 20.0, "L", "how far a fish notices its neighbours")         \
  X(field_of_view, REAL, 270.0, 0.0, 360.0, "deg",                                               \
    "visual field; the rest is a blind sector behind (the lateral line still senses it)")        \
  X(max_acceleration, REAL, 30.0, 0.1, 1000.0, "L/s^2",                                          \
    "Reynolds' acceleration budget shared by the prioritised steering requests")                 \
  X(min_turn_radius, REAL, 0.1, 0.01, 10.0, "L",                                                \
    "tightest routine turn (Webb 1983: 0.11 L in bass, 0.18 L in trout)")                       \
  X(max_turn_rate, REAL, 10.0, 0.1, 100.0, "rad/s", "fastest a fish yaws or pitches")             \
  X(max_pitch, REAL, 0.5, 0.0, 1.4, "rad", "steepest climb or dive")                              \
  X(max_bank, REAL, 0.3, 0.0, 1.0, "rad", "largest roll into a turn")                             \
  X(bank_gain, REAL, 0.1, 0.0, 10.0, "s", "roll angle per unit yaw rate (rad per rad/s)")        \
  X(turn_bend, REAL, 1.0, 0.0, 3.0, "",                                                          \
    "body bend into a turn, 1 = the body lies along its path's curvature")                       \
  X(max_bend, REAL, 1.2, 0.0, 3.0, "rad", "largest total bend of the body into a turn")          \
  X(turn_smoothing, REAL, 0.15, 0.0, 5.0, "s",                                                   \
    "time constant of the yaw rate that drives bank and bend")                                   \
  X(wander, REAL, 0.3, 0.0, 10.0, "rad/s^0.5",                                                     \
    "random turning: the heading's rotational diffusion over times long against wander_time")      \
  X(wander_time, REAL, 0.2, 0.0, 10.0, "s",                                                     \
    "how long a random turn lasts: its turn rate's correlation time (0 = white noise)")          \
  X(spawn_radius, REAL, 0.0, 0.0, kMaxCoordinate, "m",                                           \
    "radius of the sphere the fish start in; 0 = sized for the optimal distance")                \
  X(heading_spread, REAL, 0.25, 0.0, 3.15, "rad",                                                 \
    "initial headings lie within this angle of +X (pi = every direction)")                       \
  X(boundary_strength, REAL, 40.0, 0.0, 1e4, "1/s^2",                                           \
    "push back from walls, obstacles and the tank")                                              \
  X(boundary_margin, REAL, 2.0, 0.0, 100.0, "L",                                                 \
    "distance from a wall or obstacle where the push starts")                                    \
  X(obstacle_lookahead, REAL, 1.0, 0.0, 10.0, "s",                                               \
    "fish steer round what they would reach within this time")                                   \
  X(predator_reaction_distance, REAL, 4.0, 0.0, 100.0, "L",                                      \
    "distance from a predator's surface at which fish start to flee")                            \
  X(burst_speed, REAL, 10.0, 0.1, 25.0, "L/s",                                                   \
    "speed a fleeing fish holds (Videler & Wardle: about 10 L/s)")                               \
  X(flee_rate, REAL, 8.0, 0.0, 100.0, "1/s", "how hard a fish turns toward its escape heading")  \
  X(escape_acceleration, REAL, 400.0, 0.0, 2000.0, "L/s^2",                                      \
    "fast start: the acceleration a startled fish strokes toward max_speed with (0: none)")      \
  X(startle_distance, REAL, 1.5, 0.0, 100.0, "L",                                                \
    "a predator's surface this close sets off a fish's C-start, all or none (0: none)")          \
  X(min_approach, REAL, 1.0, 0.0, 100.0, "L",                                                    \
    "no fish's position (0.3 L behind the snout) comes nearer a predator's surface")               \
  X(threat_compaction, REAL, 0.0, 0.0, 0.8, "fraction",                                        \
    "under full threat the optimal distance shrinks by this fraction (a bait ball); 0: none")  \
  X(threat_cohesion, REAL, 0.0, 0.0, 20.0, "",                                                  \
    "under full threat attraction, centring and anchoring are (1 + this) times as strong")     \
  X(threat_memory, REAL, 5.0, 0.01, 600.0, "s",                                                 \
    "the school's threat level decays as exp(-t / threat_memory) once no fish is within "      \
    "predator_reaction_distance of a predator")                                                 \
  X(goal_strength, REAL, 0.4, 0.0, 100.0, "1/s",                                                 \
    "weak turn toward the goal (below schooling in priority)")                                   \
  X(goal_lookahead, REAL, 4.0, 0.0, 1000.0, "L", "how far ahead along a goal path the school aims") \
  X(goal_radius, REAL, 3.0, 0.0, 1000.0, "L", "the school has arrived within this distance")      \
  X(nav_cell_size, REAL, 1.0, 0.1, 100.0, "L",                                                   \
    "cell of the goal's navigation field round obstacles (finer: sees narrower gaps, costs more)") \
  X(max_substep, REAL, 0.01, 1e-4, 0.1, "s", "longest integration step; longer steps are split")

struct SchoolParams {
#define SHOAL_DECLARE_INT(name, def) int name = def;
#define SHOAL_DECLARE_SEED(name, def) std::uint64_t name = def;
#define SHOAL_DECLARE_REAL(name, def) double name = def;
#define SHOAL_DECLARE(name, type, def, lo, hi, unit, doc) SHOAL_DECLARE_##type(name, def)
  SHOAL_PARAMS(SHOAL_DECLARE)
#undef SHOAL_DECLARE
#undef SHOAL_DECLARE_INT
#undef SHOAL_DECLARE_SEED
#undef SHOAL_DECLARE_REAL

  /// Container the school is kept inside; kNone = open water.
  BoundaryShape boundary = BoundaryShape::kNone;
  /// Container centre, m, each coordinate within +-kMaxCoordinate.
  double boundary_center[3] = {0.0, 0.0, 0.0};
  /// Box half-extents, m; for a sphere only [0] is used, as its radius. The container lies within
  /// +-kMaxCoordinate on each axis (boundary_center +- these).
  double boundary_size[3] = {10.0, 10.0, 10.0};
  /// Point the school spawns around, m, each coordinate within +-kMaxCoordinate (with the
  /// spawn sphere, spawn_radius).
  double spawn_center[3] = {0.0, 0.0, 0.0};
};

/// Description of one scalar parameter, for bindings and UIs.
struct ParamInfo {
  const char* name;
  const char* type;  // "int", "seed" or "real"
  double default_value;
  double min;
  double max;
  const char* unit;
  const char* doc;
};

/// Every scalar parameter, in table order.
const std::vector<ParamInfo>& param_table();

/// Reads or writes a scalar parameter by name as a double; false if the name is unknown.
bool get_param(const SchoolParams& p, const std::string& name, double* out_value);
bool set_param(SchoolParams* p, const std::string& name, double value);

/// Throws std::invalid_argument naming the first parameter that is out of range, NaN or
/// infinite, or inconsistent with another (for example min_speed above max_speed).
void validate(const SchoolParams& p);

/// Checks one value against its row in the table; throws std::invalid_argument if it fails.
void validate_param(const std::string& name, double value);

/// Throws std::invalid_argument "<name> must be finite and within [-10000, 10000] m on each
/// axis, got (x, y, z)<where>" unless every coordinate of xyz is within kMaxCoordinate;
/// `where` says which one of several, such as " for fish 3".
void validate_point(const std::string& name, const double* xyz, const std::string& where = "");
void validate_point(const std::string& name, const float* xyz, const std::string& where = "");

}  // namespace shoal
