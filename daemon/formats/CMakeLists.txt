add_library(mvalign_formats STATIC
  text/delimited.cpp
  text/json.cpp
  text/toml.cpp
  text/yaml_lite.cpp
  bvh.cpp
  c3d.cpp
  calibration.cpp
  file_bytes.cpp
  joint_names.cpp
  joint_table.cpp
  keypoint_formats.cpp
  keypoints_csv.cpp
  load.cpp
  mcap.cpp
  mediapipe_json.cpp
  openpose_json.cpp
  plugin_gait.cpp
  point_csv.cpp
  settings_file.cpp
  time_map.cpp
  trc.cpp
  units.cpp)
# The text formats through Debian's libraries: JSON by nlohmann::json (header-only, one file),
# TOML by toml++ and YAML by yaml-cpp (both compiled libraries).
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
target_link_libraries(mvalign_formats PUBLIC mvalign_core PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus yaml-cpp mvalign_warnings)
