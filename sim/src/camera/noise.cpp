#include "camera/noise.hpp"

#include <numbers>

namespace lfsim::sim::camera_detail {

double inverse_normal_cdf(double p) {
  // P. J. Acklam's rational approximation (relative error 1.15e-9) ...
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x = 0.0;
  if (p < p_low) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - p_low) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // ... and one Halley step on Phi(x) = erfc(-x / sqrt 2) / 2 to full double precision.
  const double e = 0.5 * std::erfc(-x / std::numbers::sqrt2) - p;
  const double u = e * std::sqrt(2 * std::numbers::pi) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

const GaussianTable& GaussianTable::instance() {
  static const GaussianTable table;
  return table;
}

GaussianTable::GaussianTable() {
  for (int i = 1; i < kBins; ++i)
    q_[static_cast<std::size_t>(i)] = static_cast<float>(inverse_normal_cdf(static_cast<double>(i) / kBins));
  // The outer bins (-inf, c] and [-c, inf), probability 1/kBins each, become flat on
  // [a, c] and [-c, -a], a chosen so that the whole table's variance is exactly 1: the
  // flat density of the body bins overstates their share by 6.7e-5, which the tails
  // give back (a flat density on [a, c] has second moment (a^2 + a c + c^2) / 3).
  double body = 0.0;
  for (int i = 1; i < kBins - 1; ++i) {
    const double lo = q_[static_cast<std::size_t>(i)], hi = q_[static_cast<std::size_t>(i + 1)];
    body += (lo * lo + lo * hi + hi * hi) / 3.0 / kBins;
  }
  const double c = q_[1];
  const double m2 = 0.5 * (1.0 - body) * kBins;  // required second moment of one outer bin
  const double a = 0.5 * (-c - std::sqrt(c * c - 4 * (c * c - 3 * m2)));
  q_[0] = static_cast<float>(a);
  q_[kBins] = static_cast<float>(-a);
}

}  // namespace lfsim::sim::camera_detail
