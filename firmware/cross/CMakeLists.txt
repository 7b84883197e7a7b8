# Cortex-M3 builds with arm-none-eabi-gcc and picolibc (Debian's gcc-arm-none-eabi and
# picolibc-arm-none-eabi), on by default where the cross compiler is found. The core's tests run
# under qemu-system-arm (mps2-an385: a Cortex-M3 board QEMU emulates) with semihosting, in ctest.
find_program(ARM_GCC arm-none-eabi-gcc)
find_program(ARM_SIZE arm-none-eabi-size)
find_program(QEMU_ARM qemu-system-arm)
option(MVALIGN_FIRMWARE "Cross-build the sync box firmware for Cortex-M3" ON)
if(NOT MVALIGN_FIRMWARE OR NOT ARM_GCC)
  message(STATUS "sync box firmware: not cross-built (MVALIGN_FIRMWARE=${MVALIGN_FIRMWARE}, arm-none-eabi-gcc: ${ARM_GCC})")
  return()
endif()

set(SB_M3_FLAGS -mcpu=cortex-m3 -mthumb -Os -g -ffunction-sections -fdata-sections -std=c11
    -Wall -Wextra -Wpedantic --specs=picolibc.specs)
# picolibc's linker script takes the memory map as symbols: mps2-an385 has 4 MB of each at these.
set(SB_MPS2_MAP -Wl,--defsym=__flash=0x00000000 -Wl,--defsym=__flash_size=0x400000
    -Wl,--defsym=__ram=0x20000000 -Wl,--defsym=__ram_size=0x400000 -Wl,--gc-sections)

# syncbox_elf(NAME SOURCES ... [DEFINES ...] [LIBS ...]): one Cortex-M3 image from our sources.
function(syncbox_elf name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEFINES;LINK" ${ARGN})
  set(sources)
  foreach(s ${ARG_SOURCES})
    list(APPEND sources ${PROJECT_SOURCE_DIR}/firmware/${s})
  endforeach()
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${name}.elf)
  add_custom_command(OUTPUT ${out}
    COMMAND ${ARM_GCC} ${SB_M3_FLAGS} ${ARG_DEFINES} -I${PROJECT_SOURCE_DIR}/firmware ${sources} ${ARG_LINK} -o ${out}
    COMMAND ${ARM_SIZE} ${out}
    DEPENDS ${sources} ${PROJECT_SOURCE_DIR}/firmware/protocol/syncbox_protocol.h
    COMMENT "Cross-building ${name}.elf for Cortex-M3"
    VERBATIM)
  add_custom_target(${name} ALL DEPENDS ${out})
  set(${name}_ELF ${out} PARENT_SCOPE)
endfunction()

set(SB_CORE_SOURCES protocol/sb_frame.c protocol/sb_messages.c core/sb_box.c core/sb_clock64.c
    core/sb_edge_queue.c core/sb_led_code.c core/sb_trigger.c usb/usb_descriptors.c usb/usb_device.c usb/usb_vendor.c)
syncbox_elf(syncbox_core_tests_m3
  SOURCES ${SB_CORE_SOURCES} tests/sb_tests_main.c tests/fake_hal.c tests/test_protocol.c
          tests/test_clock_and_queue.c tests/test_trigger.c tests/test_box.c tests/test_usb.c
  DEFINES -DSB_TEST_QUICK
  LINK --oslib=semihost ${SB_MPS2_MAP} -lm)

# The box on QEMU's mps2-an385: the core with its protocol on the emulated UART0, for the
# end-to-end test with the host's link (client/tests/test_syncbox.py).
syncbox_elf(syncbox_mps2 SOURCES ${SB_CORE_SOURCES} boards/mps2_an385/board.c LINK ${SB_MPS2_MAP})

# The box on an STM32F103C8 ("blue pill"): the core, the USB device stack and the board layer,
# with our own start code and linker script (64 KB flash, 20 KB RAM).
syncbox_elf(syncbox_stm32f103
  SOURCES ${SB_CORE_SOURCES} boards/stm32f103/board.c boards/stm32f103/dcd_stm32f1.c boards/stm32f103/startup.c
  LINK -nostartfiles -T ${PROJECT_SOURCE_DIR}/firmware/boards/stm32f103/stm32f103c8.ld -Wl,--gc-sections)

if(MVALIGN_TESTS)
  foreach(image mps2 stm32f103)
    add_test(NAME syncbox_firmware_size_${image}
      COMMAND ${CMAKE_COMMAND} -DSIZE=${ARM_SIZE} -DELF=${syncbox_${image}_ELF} -DFLASH_BUDGET=32768 -DRAM_BUDGET=12288
              -P ${CMAKE_CURRENT_SOURCE_DIR}/check_size.cmake)
  endforeach()
endif()

if(MVALIGN_TESTS AND QEMU_ARM)
  add_test(NAME syncbox_core_qemu
    COMMAND ${QEMU_ARM} -machine mps2-an385 -cpu cortex-m3 -nographic -monitor none -serial none
            -semihosting-config enable=on,target=native -kernel ${syncbox_core_tests_m3_ELF})
  set_tests_properties(syncbox_core_qemu PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "passed: 0 failure")
endif()
