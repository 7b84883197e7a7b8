add_library(mvalign_core STATIC
  camera.cpp
  command_line.cpp
  settings.cpp
  joints.cpp
  keypoint_layouts.cpp
  sequence.cpp)
target_include_directories(mvalign_core PUBLIC ${PROJECT_SOURCE_DIR}/daemon)
target_link_libraries(mvalign_core PUBLIC Eigen3::Eigen PRIVATE mvalign_warnings)
# Eigen is the heavy header here: precompile it once and reuse it in every library that links core.
target_precompile_headers(mvalign_core PUBLIC <Eigen/Core> <Eigen/Geometry> <string> <vector>)
