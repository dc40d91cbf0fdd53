# control_host: the constrained executive (the PDP-12 side). rig_control is the executive,
# its line vision and the action-source interface; it reaches the robot only through
# hal/hardware_port.hpp. It links nothing of the simulator and no OpenCV (the binary is
# checked: tests/control_host_binary_test.py); the offline `run` harness over the
# simulated robot is sim_harness/, a binary of its own that `control_host run` executes.
add_library(rig_control executive.cpp line_vision.cpp offline_action_source.cpp)
rig_public_headers(rig_control)
target_link_libraries(rig_control PUBLIC rig_route rig_hal rig_util)

# The control host behind the CAN link (integration): the robot in another process
# (remote_port, hal/port_wire.hpp), actions from the planner (link_action_source), `serve`.
add_library(rig_control_link port_client.cpp remote_port.cpp stream_port.cpp link_action_source.cpp link_service.cpp core_image.cpp core_memory.cpp serve_command.cpp
  mcu_config_command.cpp firmware/control_config.cpp)
target_link_libraries(rig_control_link PUBLIC rig_control rig_link rig_hal PRIVATE rig_route_cli rig_cli)

# Learning by experiment (issue 11): the arm in another process (remote_manipulator,
# hal/arm_wire.hpp), each LearnAssign performed once (experiment_server), `learn-world`.
add_library(rig_control_learn experiment_server.cpp remote_manipulator.cpp learn_world_command.cpp)
rig_public_headers(rig_control_learn)
target_link_libraries(rig_control_learn PUBLIC rig_link rig_hal PRIVATE rig_cli)

add_executable(control_host main.cpp)
target_link_libraries(control_host PRIVATE rig_control_link rig_control_learn rig_cli)

rig_add_gtest(control_host_test LABEL unit
  SOURCES tests/control_host_test.cpp
  LIBS rig_sim_harness)
target_compile_definitions(control_host_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps"
  RIG_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/firmware_sim/examples"
  RIG_WORLD_CLI="$<TARGET_FILE:world>")
add_dependencies(control_host_test world)

# Allocation counting replaces the global operator new: its own binary.
rig_add_gtest(control_host_alloc_test LABEL unit
  SOURCES tests/control_host_alloc_test.cpp
  LIBS rig_sim_harness rig_control_link rig_port_server rig_control_learn rig_link_inproc)
target_compile_definitions(control_host_alloc_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# The hardware port across processes: a PortServer thread against RemoteHardwarePort.
rig_add_gtest(remote_port_test LABEL unit
  SOURCES tests/remote_port_test.cpp
  LIBS rig_sim_harness rig_control_link rig_port_server)
target_compile_definitions(remote_port_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# Benchmark (not a test): frames/s and executive tick time; writes a results file.
add_executable(control_host_bench bench/control_host_bench.cpp)
target_link_libraries(control_host_bench PRIVATE rig_sim_harness rig_cli)
target_compile_definitions(control_host_bench PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

rig_add_gtest(core_memory_test LABEL unit
  SOURCES tests/core_memory_test.cpp
  LIBS rig_control_link rig_link_inproc)
target_compile_definitions(core_memory_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# The control host as firmware (issue 27): its Linux-side reference and tests. The image is
# built by the RIG_TARGET=mcu configuration (control_host/board/).
add_subdirectory(firmware)
