#pragma once
#include <filesystem>
#include <string>
#include <vector>
namespace mvalign::app {
int run_inspect(const std::vector<std::string>& args);
int inspect_path(const std::filesystem::path& path);
}
