// mvalign inspect: what a file holds (kind, rate, frames, duration, joints or markers, gaps, units).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "formats/load.hpp"

namespace mvalign::app {

struct InspectOptions {
  MocapLoadOptions mocap;
  KeypointReadOptions keypoints;
};

int run_inspect(const std::vector<std::string>& args);
int inspect_path(const std::filesystem::path& path, const InspectOptions& options = {});

}  // namespace mvalign::app
