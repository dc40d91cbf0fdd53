cmake_minimum_required(VERSION 3.25)
project(interactive_planning_rig LANGUAGES C CXX)

# Interactive Robot Planning rig (Nagata & Tsukamoto, ETL): a planning host and a
# control host joined by a CAN data channel. See README.md for the two commands.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
# tools/check (and so CI) builds with RIG_WERROR=ON: a new warning fails the build. Off by
# default so that a newer compiler's new warnings do not stop a user's build.
option(RIG_WERROR "Treat compiler warnings as errors" OFF)
if(RIG_WERROR)
  add_compile_options(-Werror)
endif()

# Sanitizer and fuzz builds (tools/check --sanitize, tools/fuzz; see fuzz/README.md). Both
# off by default, so the normal build is unchanged.
#   RIG_SANITIZE  every target with ASan + UBSan; undefined behaviour aborts the test
#   RIG_FUZZ      also the libFuzzer targets fuzz/fuzz_*; clang only (libFuzzer is clang's);
#                 everything else gets coverage instrumentation (-fsanitize=fuzzer-no-link)
option(RIG_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(RIG_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
if(RIG_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "RIG_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
endif()
if(RIG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()
if(RIG_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Each library exposes only its own folder's headers: its public include directory is a
# directory in the build tree that holds one link, <folder> -> the source folder. A target
# sees "x/y.hpp" only when it links a library of folder x, so an include of a folder the
# target does not depend on fails to compile (tools/check_layers.py checks the edges
# between folders themselves).
# rig_folder_headers(<folder> <out var>): makes that directory; sets <out var> to it.
function(rig_folder_headers folder out)
  string(REPLACE "/" "." exposed_name "${folder}")
  set(exposed ${PROJECT_BINARY_DIR}/include/${exposed_name})
  get_filename_component(parent ${exposed}/${folder} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  if(NOT EXISTS ${exposed}/${folder})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${exposed}/${folder} SYMBOLIC)
  endif()
  set(${out} ${exposed} PARENT_SCOPE)
endfunction()

# rig_public_headers(<target> [FOLDER <folder relative to the source root>]): the
# target's public include path is its folder's (default: the current source folder).
function(rig_public_headers target)
  cmake_parse_arguments(ARG "" "FOLDER" "" ${ARGN})
  if(NOT ARG_FOLDER)
    file(RELATIVE_PATH ARG_FOLDER ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
  rig_folder_headers(${ARG_FOLDER} exposed)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${exposed})
  else()
    target_include_directories(${target} PUBLIC ${exposed})
  endif()
endfunction()

# rig_own_headers(<target>): a test or tool sees its own folder's headers (its fixtures)
# besides those of the libraries it links.
function(rig_own_headers target)
  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  rig_folder_headers(${folder} exposed)
  target_include_directories(${target} PRIVATE ${exposed})
endfunction()

# What this build is for. host: the Linux programs and their tests (everything below).
# mcu: the control host as bare-metal firmware (issue 27), selected by the toolchain file
# cmake/arm-none-eabi-cortex-m3.cmake in a build directory of its own; only the portable
# control-host code and the board support (control_host/board/<RIG_BOARD>/) are built.
set(RIG_TARGET host CACHE STRING "What to build: host (Linux) or mcu (bare-metal firmware)")
set_property(CACHE RIG_TARGET PROPERTY STRINGS host mcu)
if(RIG_TARGET STREQUAL "mcu")
  if(NOT CMAKE_CROSSCOMPILING)
    message(FATAL_ERROR "RIG_TARGET=mcu needs -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi-cortex-m3.cmake")
  endif()
  add_subdirectory(control_host/board)
  return()
elseif(NOT RIG_TARGET STREQUAL "host")
  message(FATAL_ERROR "RIG_TARGET must be host or mcu (mcu: use cmake/arm-none-eabi-cortex-m3.cmake)")
endif()

find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
# Eigen, OpenCV and nlohmann_json are found by the folders that use them (hal, firmware_sim;
# camera_emu, tools), so the lower layers (util, route, link) configure and build without.
find_package(CLI11 REQUIRED CONFIG)  # Debian libcli11-dev: the option parser of every command

enable_testing()
include(GoogleTest)

# Every test carries exactly one of these CTest labels:
#   unit - needs no CAN interface; runs anywhere.
#   can  - needs real SocketCAN (vcan/vxcan); tools/check runs these natively where the
#          kernel has vcan, otherwise inside the tools/canvm QEMU lane.
# rig_add_gtest(<target> LABEL unit|can SOURCES ... LIBS ...)
function(rig_add_gtest target)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  # controllers: real CAN controller drivers (tools/canvm --controllers 2), tools/check's
  # controllers lane.
  if(NOT ARG_LABEL MATCHES "^(unit|can|controllers)$")
    message(FATAL_ERROR "rig_add_gtest(${target}): LABEL must be unit, can or controllers")
  endif()
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  rig_own_headers(${target})
  gtest_discover_tests(${target}
    PROPERTIES LABELS ${ARG_LABEL}
    DISCOVERY_TIMEOUT 60)
endfunction()

# Low-level pieces below everything else (option parser, fixed ring).
add_subdirectory(util)
# Shared by both hosts: the route domain (map, directions, states, actions, reports).
add_subdirectory(route)
add_subdirectory(strips)
add_subdirectory(link)
# The robot's hardware as the control host sees it: the port interface, its wire protocol
# and the camera model; the executive and the simulated body both build on it.
add_subdirectory(hal)
add_subdirectory(camera_emu)
add_subdirectory(firmware_sim)
add_subdirectory(foxglove)
add_subdirectory(planning_host)
add_subdirectory(control_host)
# The offline harness: the executive on the in-process simulated robot (control_host run).
add_subdirectory(sim_harness)
# Runs as MCAP files for Foxglove and Lichtblick (issue 31).
add_subdirectory(record)
add_subdirectory(tools)
add_subdirectory(tests)
# Fuzz targets (RIG_FUZZ) and, in every build, the unit tests that replay their corpus
# and every input a campaign found (fuzz/regressions/).
add_subdirectory(fuzz)
