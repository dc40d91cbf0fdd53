# tests: cross-host and SocketCAN tests (label can run on real SocketCAN: vcan/vxcan, inside
# tools/canvm where the kernel has none; label unit needs no CAN).

rig_add_gtest(python_can_interop_test LABEL unit
  SOURCES python_can_interop_test.cpp
  LIBS rig_link)
target_compile_definitions(python_can_interop_test PRIVATE RIG_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

rig_add_gtest(socketcan_transport_test LABEL can
  SOURCES socketcan_transport_test.cpp
  LIBS rig_link)

rig_add_gtest(link_candump_test LABEL can
  SOURCES link_candump_test.cpp
  LIBS rig_link)

# The firmware's CAN path through the kernel's slcan driver and slcand (issue 27).
rig_add_gtest(slcan_kernel_test LABEL can
  SOURCES slcan_kernel_test.cpp
  LIBS rig_planner_link rig_planner_sim rig_control_link)
target_compile_definitions(slcan_kernel_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# The firmware image on the CAN channel: QEMU, slcand, the kernel's slcan driver (issue 27). The
# image is built by the unit lane (mcu_image_build), which runs first.
rig_add_gtest(firmware_link_test LABEL can
  SOURCES firmware_link_test.cpp
  LIBS rig_link)
target_compile_definitions(firmware_link_test PRIVATE
  RIG_FIRMWARE_ELF="${PROJECT_BINARY_DIR}/firmware-arm/control_host/board/lm3s6965evb/rig_firmware.elf")

rig_add_gtest(link_bad_input_test LABEL can
  SOURCES link_bad_input_test.cpp
  LIBS rig_link)
add_dependencies(link_bad_input_test candecode)
target_compile_definitions(link_bad_input_test PRIVATE RIG_CANDECODE="$<TARGET_FILE:candecode>")

# The authenticated link under cansend/canplayer attacks (PROTOCOL.md §11).
rig_add_gtest(link_auth_can_test LABEL can
  SOURCES link_auth_can_test.cpp
  LIBS rig_link)

rig_add_gtest(candecode_test LABEL unit
  SOURCES candecode_test.cpp
  LIBS rig_link rig_link_inproc)
add_dependencies(candecode_test candecode)
target_compile_definitions(candecode_test PRIVATE RIG_CANDECODE="$<TARGET_FILE:candecode>")

# The link on two real CAN controller drivers (SJA1000 in tools/canvm --controllers 2).
rig_add_gtest(controllers_link_test LABEL controllers
  SOURCES controllers_link_test.cpp
  LIBS rig_link)

rig_add_gtest(link_backpressure_test LABEL can
  SOURCES link_backpressure_test.cpp
  LIBS rig_link)

# The planning host's session on its own thread (link/link_thread.hpp).
rig_add_gtest(link_thread_test LABEL can
  SOURCES link_thread_test.cpp
  LIBS rig_link)

rig_add_gtest(candecode_live_test LABEL can
  SOURCES candecode_live_test.cpp
  LIBS rig_link)
add_dependencies(candecode_live_test candecode)
target_compile_definitions(candecode_live_test PRIVATE RIG_CANDECODE="$<TARGET_FILE:candecode>")

# End-to-end: both hosts and the robot over a vxcan pair (integration).
add_subdirectory(e2e)

# The application protocol over the link in one process (in-process bus): unit.
rig_add_gtest(link_app_test LABEL unit
  SOURCES link_app_test.cpp
  LIBS rig_planner_link rig_planner_sim rig_control_link rig_link_inproc)
target_compile_definitions(link_app_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
target_compile_options(link_app_test PRIVATE -Wno-missing-field-initializers)

# LinkActionSource back-pressure over the in-process bus (no CAN): unit.
rig_add_gtest(link_source_backpressure_test LABEL unit
  SOURCES link_source_backpressure_test.cpp
  LIBS rig_control_link rig_link_inproc)

# Every command's --help and usage errors (util/cli.hpp), on the built binaries: unit.
rig_add_gtest(command_line_test LABEL unit
  SOURCES command_line_test.cpp)
set(rig_commands planning_host planner_bench learn_bench control_host control_host_bench robot world
    genmap render_run candecode link_demo canflood bench_link)
add_dependencies(command_line_test ${rig_commands})
foreach(command IN LISTS rig_commands)
  string(TOUPPER "${command}" command_upper)
  target_compile_definitions(command_line_test PRIVATE RIG_${command_upper}="$<TARGET_FILE:${command}>")
endforeach()
target_compile_definitions(command_line_test PRIVATE RIG_TOOLS_DEMO="${PROJECT_SOURCE_DIR}/tools/demo")

# Layering (issue 9): include edges between folders point one way, and the shipped
# control_host binary carries no OpenCV and no simulator: unit.
add_test(NAME Layers.IncludeEdgesPointOneWay
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layers_test.py layers ${PROJECT_SOURCE_DIR})
add_test(NAME Layers.ControlHostBinaryHasNoSimulatorNorOpenCv
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layers_test.py binary $<TARGET_FILE:control_host>)
set_tests_properties(Layers.IncludeEdgesPointOneWay Layers.ControlHostBinaryHasNoSimulatorNorOpenCv
  PROPERTIES LABELS unit)

# Several control hosts on one bus (issue 13): FleetLink on real SocketCAN.
rig_add_gtest(fleet_link_can_test LABEL can
  SOURCES fleet_link_can_test.cpp
  LIBS rig_link)
