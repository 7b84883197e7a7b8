// A smooth random process in [-1, 1]: a sum of random sinusoids with incommensurate periods
// between `min_period_s` and `max_period_s`, normalised by its amplitude bound.
#pragma once

#include <cmath>
#include <random>
#include <vector>

namespace mvalign::sim {

class SmoothProcess {
 public:
  SmoothProcess(std::mt19937& rng, double min_period_s, double max_period_s, int terms = 24) {
    std::uniform_real_distribution<double> u(0, 1);
    double total = 0;
    for (int k = 0; k < terms; ++k) {
      const double period = min_period_s * std::pow(max_period_s / min_period_s, u(rng));
      const double amp = 0.3 + u(rng);
      terms_.push_back({2 * M_PI / period, 2 * M_PI * u(rng), amp});
      total += amp;
    }
    for (auto& t : terms_) t.amp /= total;
  }
  double operator()(double t) const {
    double v = 0;
    for (const auto& term : terms_) v += term.amp * std::sin(term.w * t + term.phase);
    return v;
  }

 private:
  struct Term { double w, phase, amp; };
  std::vector<Term> terms_;
};

}  // namespace mvalign::sim
