// Small synthetic marker sequences shared by the format tests.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "core/sequence.hpp"

namespace mvalign::testing {

// `markers` points moving on circles of different radii, with a gap in marker 1 at frames 3-5.
inline MarkerSequence moving_markers(int frames = 20, int markers = 3, double rate_hz = 100) {
  MarkerSequence m;
  for (int i = 0; i < markers; ++i) m.names.push_back("M" + std::to_string(i + 1));
  m.rate_hz = rate_hz;
  m.first_frame = 1;
  m.resize(frames);
  for (int f = 0; f < frames; ++f)
    for (int i = 0; i < markers; ++i) {
      const std::size_t k = m.at(f, i);
      if (i == 1 && f >= 3 && f <= 5) continue;
      const double a = 0.1 * f + i;
      m.position_m[k] = {0.2 * (i + 1) * std::cos(a), 0.3 * std::sin(a), 0.5 + 0.6 * i};
      m.valid[k] = 1;
      m.residual_m[k] = 0.001f * static_cast<float>(i + 1);
    }
  return m;
}

}  // namespace mvalign::testing
