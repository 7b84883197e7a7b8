// mvalign align / eval / sample: the CLI's work on recorded files.
#pragma once

#include <string>
#include <vector>

namespace mvalign::app {

int run_align(const std::vector<std::string>& args);
int run_eval(const std::vector<std::string>& args);
int run_sample(const std::vector<std::string>& args);
int run_overlay(const std::vector<std::string>& args);
int run_triangulate(const std::vector<std::string>& args);  // triangulate_command.cpp

}  // namespace mvalign::app
