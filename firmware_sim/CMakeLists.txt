# firmware_sim: the simulated robot body (differential drive, encoders, odometry noise),
# the real world it drives on (map + truth overlay, editable over a control socket), and
# SimHardwarePort, the control host's only way in (control_host/hardware_port.hpp).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(rig_firmware_sim diff_drive.cpp world.cpp world_control.cpp sim.cpp sim_events.cpp truth_file.cpp fleet.cpp)
rig_public_headers(rig_firmware_sim)
target_link_libraries(rig_firmware_sim PUBLIC rig_route rig_camera_emu Eigen3::Eigen)

# world: edit a running simulator's world (block/unblock cells, vanish lines, obstacles).
add_executable(world world_cli.cpp)
target_link_libraries(world PRIVATE rig_firmware_sim rig_cli)

rig_add_gtest(firmware_sim_test LABEL unit
  SOURCES tests/firmware_sim_test.cpp
  LIBS rig_firmware_sim)
target_compile_definitions(firmware_sim_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

rig_add_gtest(sim_events_test LABEL unit
  SOURCES tests/sim_events_test.cpp
  LIBS rig_firmware_sim)
target_compile_definitions(sim_events_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# robot: the simulated robot as its own process, serving the control host's hardware port
# (port_server, control_host/port_wire.hpp) and the world control socket.
add_library(rig_port_server port_server.cpp robot_fleet.cpp)
target_link_libraries(rig_port_server PUBLIC rig_firmware_sim rig_hal)
add_executable(robot robot_main.cpp)
target_link_libraries(robot PRIVATE rig_port_server rig_route_cli)

# fleet_truth: the closest approach of any two bodies over a fleet run's truth logs.
add_executable(fleet_truth fleet_truth_main.cpp)
target_link_libraries(fleet_truth PRIVATE rig_firmware_sim rig_cli)
rig_add_gtest(fleet_sim_test LABEL unit
  SOURCES tests/fleet_test.cpp
  LIBS rig_firmware_sim rig_port_server rig_control_link)
add_dependencies(fleet_sim_test fleet_truth)
target_compile_definitions(fleet_sim_test PRIVATE RIG_FLEET_TRUTH="$<TARGET_FILE:fleet_truth>")

# The manipulator world of a learning run (issue 11): the true PDDL domain (strips/) behind
# hal/manipulator.hpp, and `arm`, its own process serving it over hal/arm_wire.hpp.
add_library(rig_manipulator manipulator_world.cpp)
rig_public_headers(rig_manipulator)
target_link_libraries(rig_manipulator PUBLIC rig_strips rig_hal)
add_executable(arm arm_main.cpp)
target_link_libraries(arm PRIVATE rig_manipulator rig_cli)
