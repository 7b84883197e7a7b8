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
  trc.cpp
  units.cpp)
target_link_libraries(mvalign_formats PUBLIC mvalign_core PRIVATE mvalign_warnings)
