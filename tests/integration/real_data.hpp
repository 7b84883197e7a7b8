// Where the real recordings are: MVALIGN_DATA_DIR, else ../shared/data beside the checkout.
#pragma once

#include <cstdlib>
#include <filesystem>

namespace mvalign::testing {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("MVALIGN_DATA_DIR")) return env;
  return MVALIGN_SHARED_DATA;
}

}  // namespace mvalign::testing
