# The control host as bare-metal firmware (RIG_TARGET=mcu, issue 27), configured through
# cmake/arm-none-eabi-cortex-m3.cmake in a build directory of its own.
#
#   rig_mcu_portable  the control host's portable code: the SAME source files the Linux
#                     build compiles (route, hal's camera model, line vision, the executive
#                     with its fixed tick, deadline monitor and action queue; link's
#                     freestanding SipHash-2-4 and frame MAC, the first pieces of the
#                     link's port), unchanged
#   rig_mcu_bench     the firmware's bench (control_host/firmware/bench.cpp): a synthetic
#                     robot for the executive, also built for Linux as firmware_reference
#   <RIG_BOARD>/      the board support and the image: the only code that knows the board
set(top ${PROJECT_SOURCE_DIR})

# hal/camera_geometry.cpp uses Eigen (header-only, fixed-size matrices: no heap). Debian's
# libeigen3-dev is a host package, its headers are target-neutral.
find_path(RIG_EIGEN_INCLUDE_DIR Eigen/Dense PATHS /usr/include/eigen3 NO_DEFAULT_PATH
  NO_CMAKE_FIND_ROOT_PATH REQUIRED)

add_library(rig_mcu_portable STATIC
  ${top}/util/text_line.cpp
  ${top}/link/siphash.cpp
  ${top}/link/auth_mac.cpp
  ${top}/link/can_id.cpp
  ${top}/link/crc.cpp
  ${top}/link/messages.cpp
  ${top}/link/segment.cpp
  ${top}/link/session.cpp
  ${top}/link/slcan.cpp
  ${top}/link/slcan_transport.cpp
  ${top}/route/route.cpp
  ${top}/route/route_map.cpp
  ${top}/hal/camera_geometry.cpp
  ${top}/control_host/line_vision.cpp
  ${top}/control_host/executive.cpp
  ${top}/control_host/core_image.cpp
  ${top}/control_host/link_action_source.cpp
  ${top}/control_host/link_service.cpp
  ${top}/control_host/port_client.cpp
  ${top}/control_host/stream_port.cpp)
foreach(folder util route hal link control_host)
  rig_public_headers(rig_mcu_portable FOLDER ${folder})
endforeach()
set_source_files_properties(${top}/hal/camera_geometry.cpp PROPERTIES
  INCLUDE_DIRECTORIES ${RIG_EIGEN_INCLUDE_DIR})
# Eigen's own headers are not held to this project's warnings.
target_compile_options(rig_mcu_portable PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-isystem${RIG_EIGEN_INCLUDE_DIR}>)

# rig_mcu_console: the console's lines and BOOT line (control_host/firmware/console.hpp).
add_library(rig_mcu_console STATIC ${top}/control_host/firmware/console.cpp)
target_link_libraries(rig_mcu_console PUBLIC rig_mcu_portable)

add_library(rig_mcu_bench STATIC ${top}/control_host/firmware/bench.cpp
  ${top}/control_host/firmware/link_check.cpp)
target_link_libraries(rig_mcu_bench PUBLIC rig_mcu_console)

# rig_mcu_control: what the control-host image adds to the portable code: its
# configuration sector, core memory in the robot port's RAM, the console.
add_library(rig_mcu_control STATIC ${top}/control_host/firmware/control_config.cpp
  ${top}/control_host/firmware/port_core_store.cpp)
target_link_libraries(rig_mcu_control PUBLIC rig_mcu_console)

add_subdirectory(${RIG_BOARD})
