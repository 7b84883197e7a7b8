cmake_minimum_required(VERSION 3.25)
project(mvalign VERSION 0.1.0 LANGUAGES C CXX)

# Options (ARCHITECTURE.md). MVALIGN_WITH_USB joins with the code that uses it.
option(MVALIGN_WITH_GST "Capture from GStreamer pipelines (gst: sources)" ON)
option(MVALIGN_WITH_ARAVIS "Capture from GenICam cameras through Aravis (aravis: sources)" ON)
option(MVALIGN_BENCH "Build the benchmarks in tests/bench" ON)
option(MVALIGN_TESTS "Build the tests" ON)
option(MVALIGN_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(MVALIGN_WERROR "Treat warnings as errors (CI turns this on)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# One place for warnings: every target of ours links this interface.
add_library(mvalign_warnings INTERFACE)
# Designated initializers that leave members at their defaults are idiomatic C++20, not a mistake.
# GCC 12 reports -Wfree-nonheap-object falsely inside std::vector when it inlines deeply (GCC bug
# 108088 and kin), so that one is off for GCC.
target_compile_options(mvalign_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>
  $<$<CXX_COMPILER_ID:GNU>:-Wno-free-nonheap-object>)
if(MVALIGN_WERROR)
  target_compile_options(mvalign_warnings INTERFACE -Werror)
endif()

# Native dependencies, all Debian 12 packages (.ci/debian-packages.txt lists them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d imgproc imgcodecs videoio)
find_package(FlatBuffers REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_program(FLATC flatc REQUIRED)

enable_testing()

add_subdirectory(proto)
add_subdirectory(firmware)
add_subdirectory(daemon)
add_subdirectory(sim)
if(MVALIGN_TESTS)
  add_subdirectory(tests)
endif()
if(MVALIGN_BENCH)
  add_subdirectory(tests/bench)
endif()
if(MVALIGN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
