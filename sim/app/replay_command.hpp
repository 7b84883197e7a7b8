// `mvalign-sim replay`: a recording (.mcap) or a freshly synthesised session over ZeroMQ.
#pragma once

#include <string>
#include <vector>

namespace mvalign::sim {

int run_replay(const std::vector<std::string>& argv);

}  // namespace mvalign::sim
