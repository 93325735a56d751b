#include "swim_wave.h"

#include <algorithm>
#include <cmath>
#include <complex>

namespace shoal {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Phasor = std::complex<double>;

// Half-amplitude of the midline's sideways swing along the body, in body lengths, at arc
// position x (0 snout, 1 tail tip): Videler & Hess (1984) for mackerel, as used by Maertens et
// al. (2017). 0.02 at the snout, a minimum of about 0.0095 near x = 0.25, 0.1 at the tail.
double carangiform_envelope(double x) { return 0.02 - 0.0825 * x + 0.1625 * x * x; }

// Joint positions along the unit body, snout (0) to tail tip (1).
std::array<double, kBoneCount + 1> joint_positions() {
  const auto fractions = bone_length_fractions();
  std::array<double, kBoneCount + 1> x{};
  for (int k = 0; k < kBoneCount; ++k) x[k + 1] = x[k] + fractions[k];
  return x;
}

// The shape of an unscaled wave. The midline is y(x, phi) = h(x) sin(phi - 2 pi x / lambda),
// i.e. y = Im(e^{i phi} Y(x)) with the phasor Y(x) = h(x) e^{-2 pi i x / lambda}.
//
// The chain hangs from the snout, which stays on the fish frame's axis, while a real snout
// swings by h(0) = 0.02 L. So the chain takes the published shape moved rigidly to put the
// snout on the axis: Y_c(x) = Y(x) - Y(0) - x S, a translation and a rotation about the snout,
// with the rotation S the one that keeps Y_c closest to Y over the joints in least squares:
// minimising sum_j |Y(0) + x_j S|^2 gives S = -Y(0) sum_j x_j / sum_j x_j^2. (Over the body
// this lands within about 0.006 L of the published half-amplitudes.)
//
// Segment k's slope dy/dx is the phasor S_k = (Y_c(x_{k+1}) - Y_c(x_k)) / len_k. A chain
// pointing backwards along -X with slope s has direction angle pi - atan(s) ~ pi - s, and by
// the forward kinematics convention that angle is pi + sum_{j<=k} theta_j, so
// theta_k = -(s_k - s_{k-1}) with s_{-1} = 0 (the fish frame). Each theta_k is thus
// Im(e^{i phi} J_k) with J_k = -(S_k - S_{k-1}): a sinusoid |J_k| sin(phi - d_k) with
// d_k = -arg J_k. The small-slope step is corrected afterwards by scaling the amplitudes until
// the exact forward kinematics gives the requested tail swing.
WaveShape unscaled_wave(double wavelength) {
  const auto x = joint_positions();
  const auto fractions = bone_length_fractions();
  const double wavenumber = 2.0 * kPi / wavelength;
  std::array<Phasor, kBoneCount + 1> midline{};
  double sum_x = 0.0;
  double sum_x2 = 0.0;
  for (int j = 0; j <= kBoneCount; ++j) {
    midline[j] = carangiform_envelope(x[j]) * std::polar(1.0, -wavenumber * x[j]);
    sum_x += x[j];
    sum_x2 += x[j] * x[j];
  }
  const Phasor snout = midline[0];
  const Phasor rotation = -snout * (sum_x / sum_x2);
  for (int j = 0; j <= kBoneCount; ++j) midline[j] -= snout + x[j] * rotation;

  WaveShape wave;
  Phasor previous_slope = 0.0;
  double previous_delay = 0.0;
  for (int k = 0; k < kBoneCount; ++k) {
    const Phasor slope = (midline[k + 1] - midline[k]) / fractions[k];
    const Phasor joint = -(slope - previous_slope);
    wave.amplitude[k] = std::abs(joint);
    // Unwrap: of the delays equal modulo a turn, take the one nearest to what the wave's travel
    // from the previous joint predicts, 2 pi (x_k - x_{k-1}) / lambda, so d_k reads as a lag.
    const double predicted = previous_delay + wavenumber * (x[k] - (k ? x[k - 1] : 0.0));
    double delay = -std::arg(joint);
    delay += 2.0 * kPi * std::round((predicted - delay) / (2.0 * kPi));
    wave.delay[k] = delay;
    previous_delay = delay;
    previous_slope = slope;
  }
  return wave;
}

WaveShape scaled(WaveShape wave, double factor) {
  for (double& a : wave.amplitude) a *= factor;
  return wave;
}

}  // namespace

std::array<double, kBoneCount> bone_length_fractions() {
  // Head bone longest (the rigid skull), then steadily shorter toward the tail fin.
  constexpr std::array<double, kBoneCount> weights = {1.30, 1.20, 1.12, 1.06, 1.00,
                                                      0.94, 0.88, 0.80, 0.70, 0.60};
  double total = 0.0;
  for (double w : weights) total += w;
  std::array<double, kBoneCount> fractions{};
  for (int k = 0; k < kBoneCount; ++k) fractions[k] = weights[k] / total;
  return fractions;
}

WaveTable make_wave_table(const WaveShape& wave) {
  const auto fractions = bone_length_fractions();
  WaveTable t{};
  for (int k = 0; k < kBoneCount; ++k) {
    t.amplitude[k] = float(wave.amplitude[k]);
    t.cos_delay[k] = float(std::cos(wave.delay[k]));
    t.sin_delay[k] = float(std::sin(wave.delay[k]));
    t.arc[k] = 0.5f * float(fractions[k] + (k ? fractions[k - 1] : 0.0));
  }
  return t;
}

double tail_tip_lateral(const std::array<double, kBoneCount>& angles) {
  const auto fractions = bone_length_fractions();
  // Each segment points at pi + bend from the snout, and sin(pi + bend) = -sin(bend): summed
  // from the bends themselves, tiny angles keep their precision (pi + 1e-30 would round to pi).
  double bend = 0.0;
  double y = 0.0;
  for (int k = 0; k < kBoneCount; ++k) {
    bend += angles[k];
    y -= fractions[k] * std::sin(bend);
  }
  return y;
}

double tail_swing(const WaveShape& wave) {
  constexpr int kSamples = 1024;
  double lo = 0.0;
  double hi = 0.0;
  for (int s = 0; s < kSamples; ++s) {
    const double phi = 2.0 * kPi * s / kSamples;
    std::array<double, kBoneCount> angles{};
    for (int k = 0; k < kBoneCount; ++k) {
      angles[k] = wave.amplitude[k] * std::sin(phi - wave.delay[k]);
    }
    const double y = tail_tip_lateral(angles);
    lo = s == 0 ? y : std::min(lo, y);
    hi = s == 0 ? y : std::max(hi, y);
  }
  return hi - lo;
}

WaveShape make_wave_shape(double tail_amplitude, double wavelength) {
  const WaveShape base = unscaled_wave(wavelength);
  if (tail_amplitude <= 0.0) return scaled(base, 0.0);
  // The swing grows almost linearly with the amplitude scale; a few fixed-point steps on
  // factor <- factor * target / swing(factor) converge to well below a micro body length.
  // Below 1e-3 L the swing is linear to a part in a million: calibrate there and scale.
  const double target = std::max(tail_amplitude, 1e-3);
  double factor = target / tail_swing(base);
  for (int iteration = 0; iteration < 8; ++iteration) {
    factor *= target / tail_swing(scaled(base, factor));
  }
  return scaled(base, factor * (tail_amplitude / target));
}

}  // namespace shoal
