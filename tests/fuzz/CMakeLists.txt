# libFuzzer targets (clang only): cmake -DMVALIGN_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...
# tests/fuzz/run.sh builds and runs each for a bounded time from the committed seed inputs.
foreach(target C3D BVH TRC POINT_CSV KEYPOINTS_CSV OPENPOSE JSON TOML CALIBRATION ENVELOPE MCAP SYNCBOX)
  string(TOLOWER ${target} name)
  add_executable(fuzz_${name} fuzz_target.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE MVALIGN_FUZZ_${target})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE mvalign_formats mvalign_io)
endforeach()
target_link_libraries(fuzz_syncbox PRIVATE mvalign_syncbox)
