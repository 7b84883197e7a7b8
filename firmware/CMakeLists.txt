# The sync box firmware: the portable core and protocol (also linked by the host link in
# daemon/io/syncbox), its tests on the host, and the Cortex-M3 build of those tests run
# under QEMU (mps2-an385, semihosting) where arm-none-eabi-gcc and qemu-system-arm are found.
add_library(syncbox_core STATIC
  protocol/sb_frame.c
  protocol/sb_messages.c
  core/sb_box.c
  core/sb_clock64.c
  core/sb_edge_queue.c
  core/sb_led_code.c
  core/sb_trigger.c
  usb/usb_descriptors.c
  usb/usb_device.c
  usb/usb_vendor.c)
target_include_directories(syncbox_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(syncbox_core PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON POSITION_INDEPENDENT_CODE ON)
target_compile_options(syncbox_core PRIVATE -Wall -Wextra -Wpedantic -Wconversion -Wno-sign-conversion $<$<BOOL:${MVALIGN_WERROR}>:-Werror>)

set(SYNCBOX_TEST_SOURCES
  tests/sb_tests_main.c tests/fake_hal.c tests/test_protocol.c tests/test_clock_and_queue.c
  tests/test_trigger.c tests/test_box.c tests/test_usb.c)

if(MVALIGN_TESTS)
  add_executable(syncbox_core_tests ${SYNCBOX_TEST_SOURCES})
  target_link_libraries(syncbox_core_tests PRIVATE syncbox_core m)
  set_target_properties(syncbox_core_tests PROPERTIES C_STANDARD 11)
  target_compile_options(syncbox_core_tests PRIVATE -Wall -Wextra $<$<BOOL:${MVALIGN_WERROR}>:-Werror>)
  add_test(NAME syncbox_core_host COMMAND syncbox_core_tests)
endif()

# The core on a simulated board behind a TCP port (the box's fake for tests and demos).
add_library(syncbox_soft_board STATIC host/soft_board.c)
target_link_libraries(syncbox_soft_board PUBLIC syncbox_core)
set_target_properties(syncbox_soft_board PROPERTIES C_STANDARD 11)
add_executable(syncbox-softbox host/softbox_main.c)
target_link_libraries(syncbox-softbox PRIVATE syncbox_soft_board)
set_target_properties(syncbox-softbox PROPERTIES C_STANDARD 11)

add_subdirectory(cross)
