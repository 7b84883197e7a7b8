find_package(GTest REQUIRED)
include(GoogleTest)

# Real data lives beside the checkout (../shared/data); tests skip with a message without it.
set(MVALIGN_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of real test data")
set(MVALIGN_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_executable(mvalign_unit_tests
  unit/c3d_test.cpp
  unit/capture_test.cpp
  unit/camera_pose_test.cpp
  unit/calibration_test.cpp
  unit/camera_test.cpp
  unit/codec_test.cpp
  unit/bvh_test.cpp
  unit/global_offset_test.cpp
  unit/joints_test.cpp
  unit/keypoint_cleaner_test.cpp
  unit/keypoints_test.cpp
  unit/offline_aligner_test.cpp
  unit/offline_stages_test.cpp
  unit/pairing_test.cpp
  unit/online_aligner_test.cpp
  unit/online_parts_test.cpp
  unit/performer_test.cpp
  unit/taiji_performer_test.cpp
  unit/plugin_gait_test.cpp
  unit/point_table_test.cpp
  unit/recording_test.cpp
  unit/robustness_test.cpp
  unit/session_test.cpp
  unit/settings_test.cpp
  unit/subframe_shift_test.cpp
  unit/limb_labels_test.cpp
  unit/linear_warp_lock_test.cpp
  unit/sync_clock_test.cpp
  unit/sync_offsets_test.cpp
  unit/syncbox_host_test.cpp
  unit/temporal_warp_test.cpp
  unit/warp_smoothing_test.cpp
  unit/text_parsers_test.cpp
  unit/transport_test.cpp
  unit/input_gate_test.cpp
  unit/curve_access_test.cpp)
target_include_directories(mvalign_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mvalign_unit_tests PRIVATE
  MVALIGN_TEST_DATA="${MVALIGN_TEST_DATA}" MVALIGN_SHARED_DATA="${MVALIGN_SHARED_DATA}")
target_link_libraries(mvalign_unit_tests PRIVATE mvalign_app mvalign_daemon mvalign_io mvalign_transport mvalign_capture mvalign_sim mvalign_syncbox syncbox_soft_board GTest::gtest_main mvalign_warnings)
gtest_discover_tests(mvalign_unit_tests DISCOVERY_TIMEOUT 60)

add_executable(mvalign_real_data_tests integration/bandai_chain_test.cpp integration/real_data_test.cpp)
target_include_directories(mvalign_real_data_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mvalign_real_data_tests PRIVATE MVALIGN_SHARED_DATA="${MVALIGN_SHARED_DATA}")
target_link_libraries(mvalign_real_data_tests PRIVATE mvalign_app mvalign_daemon mvalign_sim GTest::gtest_main mvalign_warnings)
gtest_discover_tests(mvalign_real_data_tests DISCOVERY_TIMEOUT 60)

# Wire format evolution: every change must conform to the kept baseline (append-only).
add_test(NAME proto_conform
  COMMAND ${FLATC} --conform ${MVALIGN_SCHEMA_BASELINE} ${MVALIGN_SCHEMA})

# The generated Python is committed for pip install; regenerating it must change nothing.
add_test(NAME proto_python_up_to_date
  COMMAND ${CMAKE_COMMAND} -DFLATC=${FLATC} -DSCHEMA=${MVALIGN_SCHEMA}
          -DCOMMITTED=${PROJECT_SOURCE_DIR}/client/mvalign/proto -DWORK=${CMAKE_CURRENT_BINARY_DIR}/pygen
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_python_codegen.cmake)

# The algorithm library stays free of I/O (ARCHITECTURE.md).
add_test(NAME align_has_no_io_includes
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/daemon/align -P ${CMAKE_CURRENT_SOURCE_DIR}/check_align_no_io.cmake)

# The algorithm library stays in small pieces: no function over 80 lines, no file over 500.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME align_code_size
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_code_size.py ${PROJECT_SOURCE_DIR}/daemon/align --max-function 80 --max-file 500)

# The CLI on the built-in sample and on a broken file (clear error, non-zero exit).
add_test(NAME cli_inspect_sample COMMAND mvalign inspect --sample ${CMAKE_CURRENT_BINARY_DIR}/sample)
add_test(NAME cli_inspect_broken COMMAND mvalign inspect ${MVALIGN_TEST_DATA}/broken/truncated_header.c3d)
set_tests_properties(cli_inspect_broken PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_capture COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/cli_capture.sh $<TARGET_FILE:mvalign-capture>
         ${CMAKE_CURRENT_BINARY_DIR}/cli_capture)
add_test(NAME cli_align_sample COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/cli_align.sh $<TARGET_FILE:mvalign>
         ${CMAKE_CURRENT_BINARY_DIR}/cli_align)

# The sync box's libusb link against umockdev recordings of its traffic.
add_executable(syncbox_usb_test integration/syncbox_usb_test.cpp)
target_link_libraries(syncbox_usb_test PRIVATE mvalign_syncbox mvalign_transport mvalign_warnings)
# The hotplug scenario adds the box to a running testbed (libumockdev); without it, that one is skipped.
pkg_check_modules(UMOCKDEV IMPORTED_TARGET umockdev-1.0)
if(UMOCKDEV_FOUND)
  target_link_libraries(syncbox_usb_test PRIVATE PkgConfig::UMOCKDEV)
  target_compile_definitions(syncbox_usb_test PRIVATE MVALIGN_HAVE_UMOCKDEV=1)
endif()
add_test(NAME syncbox_usb_umockdev COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/syncbox_usb.sh $<TARGET_FILE:syncbox_usb_test>)
set_tests_properties(syncbox_usb_umockdev PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 200)
