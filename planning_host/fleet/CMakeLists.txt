# fleet: several robots on one route map (issue 13) — conflict-free plans in space and
# time (prioritised planning, conflict-based search) and the execution dependencies that
# keep them safe when timing drifts. See README.md.
find_package(nlohmann_json 3 REQUIRED)  # the console's messages (fleet_console.cpp)
add_library(rig_fleet fleet_plan.cpp space_time_search.cpp fleet_planner.cpp)
rig_public_headers(rig_fleet)
target_link_libraries(rig_fleet PUBLIC rig_planner PRIVATE rig_route_gen)

# `planning_host fleet` (fleet_command.hpp).
add_library(rig_fleet_cli fleet_command.cpp)
target_link_libraries(rig_fleet_cli PUBLIC rig_fleet rig_cli PRIVATE rig_route_cli)

rig_add_gtest(fleet_test LABEL unit
  SOURCES tests/fleet_test.cpp
  LIBS rig_fleet rig_fleet_cli rig_route_gen)
target_compile_definitions(fleet_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# The planning host driving several robots over one FleetLink (fleet_serve.hpp).
add_library(rig_fleet_serve fleet_serve.cpp fleet_report.cpp)
target_link_libraries(rig_fleet_serve PUBLIC rig_fleet rig_planner_link PRIVATE rig_json)
# `planning_host fleet-serve` (fleet_serve_command.hpp).
add_library(rig_fleet_serve_cli fleet_serve_command.cpp)
target_link_libraries(rig_fleet_serve_cli PUBLIC rig_fleet_serve PRIVATE rig_serve_loop rig_fleet_cli rig_fleet_console rig_cli)
target_compile_definitions(rig_fleet_serve_cli PRIVATE RIG_CONSOLE_WEB_DIR="${PROJECT_SOURCE_DIR}/planning_host/console/web")

rig_add_gtest(fleet_serve_test LABEL unit
  SOURCES tests/fleet_serve_test.cpp
  LIBS rig_fleet_serve rig_fleet_console rig_planner_sim rig_control_link rig_link_inproc rig_util nlohmann_json::nlohmann_json)
target_compile_definitions(fleet_serve_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
rig_folder_headers(tests top_tests_headers)  # tests/action_source_support.hpp
target_include_directories(fleet_serve_test PRIVATE ${top_tests_headers})

# Benchmark (not a test): prioritised planning vs CBS vs each robot alone, 2..15 robots.
add_executable(fleet_bench bench/fleet_bench.cpp)
target_link_libraries(fleet_bench PRIVATE rig_fleet rig_route_gen rig_cli)

# The operator console's messages for a fleet (fleet_console.hpp; the page: ../console/web).
add_library(rig_fleet_console fleet_console.cpp)
target_link_libraries(rig_fleet_console PUBLIC rig_fleet_serve rig_console PRIVATE rig_util nlohmann_json::nlohmann_json)
