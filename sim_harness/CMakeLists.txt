# sim_harness: the executive on the in-process simulated robot, offline (no planner, no
# link): `control_host run`. Its own binary, control_host_run, so that the shipped
# control_host carries none of the simulator; control_host execs it for `run` and finds it
# in its own directory (hence the output directory below).
add_library(rig_sim_harness simulated_robot.cpp run_command.cpp)
rig_public_headers(rig_sim_harness)
target_link_libraries(rig_sim_harness PUBLIC rig_control rig_firmware_sim PRIVATE rig_route_cli)

add_executable(control_host_run run_main.cpp)
target_link_libraries(control_host_run PRIVATE rig_sim_harness rig_cli)
set_target_properties(control_host_run PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/control_host)
add_dependencies(control_host control_host_run)  # `control_host run` works after building control_host
