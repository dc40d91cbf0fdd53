# planning_host: the MELCOM 7500 side — PSS planner (pss/, domain-independent), the route
# domain planner with DEQ_P/DEQ_E, history map and re-planning, and the planning_host CLI.

# The PSS core is header-only and domain-independent (the learner's blocks world uses it too).
add_library(rig_pss INTERFACE)
rig_public_headers(rig_pss FOLDER planning_host/pss)

rig_add_gtest(pss_test LABEL unit
  SOURCES pss/tests/pss_test.cpp
  LIBS rig_pss)

add_library(rig_planner
  operator_command.cpp route_domain.cpp pfs_global.cpp decision_graph.cpp dp_search.cpp history_map.cpp estimate.cpp trace.cpp planner.cpp)
rig_public_headers(rig_planner)
target_link_libraries(rig_planner PUBLIC rig_pss rig_route PRIVATE rig_json)
# Trace events are built with designated initializers; the omitted members have default
# member initializers, which GCC 12 still warns about.
target_compile_options(rig_planner PRIVATE -Wno-missing-field-initializers)

add_library(rig_planner_sim sim_executor.cpp plan_command.cpp)
target_link_libraries(rig_planner_sim PUBLIC rig_planner rig_route_gen PRIVATE rig_route_cli)
target_compile_options(rig_planner_sim PRIVATE -Wno-missing-field-initializers)

# The planner behind the CAN link (integration): journal, link server.
add_library(rig_planner_link journal.cpp link_server.cpp)
target_link_libraries(rig_planner_link PUBLIC rig_planner rig_link)
target_compile_options(rig_planner_link PRIVATE -Wno-missing-field-initializers)

# The live operator console (console/README.md).
add_subdirectory(console)

# The one loop of the serve commands, one robot's and the fleet's (serve_loop.hpp).
add_library(rig_serve_loop serve_loop.cpp)
target_link_libraries(rig_serve_loop PUBLIC rig_planner_link rig_console PRIVATE rig_util)

rig_add_gtest(serve_loop_test LABEL unit
  SOURCES tests/serve_loop_test.cpp
  LIBS rig_serve_loop rig_util)

# `planning_host serve --report` (serve_report.hpp).
add_library(rig_serve_report serve_report.cpp)
target_link_libraries(rig_serve_report PUBLIC rig_planner_link PRIVATE rig_json)

rig_add_gtest(serve_report_test LABEL unit
  SOURCES tests/serve_report_test.cpp
  LIBS rig_serve_report rig_json)
target_compile_definitions(serve_report_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
target_compile_options(serve_report_test PRIVATE -Wno-missing-field-initializers)

# The live view (live_view.hpp): the planner's streams on the Foxglove server (foxglove/).
add_library(rig_live_view live_view.cpp)
target_link_libraries(rig_live_view PUBLIC rig_planner rig_cli PRIVATE rig_foxglove rig_foxglove_server rig_console rig_json)
target_compile_options(rig_live_view PRIVATE -Wno-missing-field-initializers)

# `planning_host serve`: the link server's loop, with the console and the live view beside it.
add_library(rig_planner_serve serve_command.cpp)
target_link_libraries(rig_planner_serve PUBLIC rig_planner_link PRIVATE rig_serve_loop rig_serve_report rig_console rig_live_view rig_route_cli)
target_compile_options(rig_planner_serve PRIVATE -Wno-missing-field-initializers)
target_compile_definitions(rig_planner_serve PRIVATE RIG_CONSOLE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/console/web")

add_executable(planning_host main.cpp)
target_link_libraries(planning_host PRIVATE rig_planner_sim rig_planner_serve rig_console rig_learn rig_fleet_cli rig_fleet_serve_cli rig_cli)

rig_add_gtest(planner_test LABEL unit
  SOURCES tests/planner_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(planner_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
target_compile_options(planner_test PRIVATE -Wno-missing-field-initializers)

rig_add_gtest(shortest_route_test LABEL unit
  SOURCES tests/shortest_route_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(shortest_route_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

rig_add_gtest(local_mode_test LABEL unit
  SOURCES tests/local_mode_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(local_mode_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# Liveness as a property (issue 32): seeded maps, blockages and fault mixes; every run ends.
rig_add_gtest(liveness_test LABEL unit
  SOURCES tests/liveness_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(liveness_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

rig_add_gtest(pfs_global_test LABEL unit
  SOURCES tests/pfs_global_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(pfs_global_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

rig_add_gtest(dp_search_test LABEL unit
  SOURCES tests/dp_search_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(dp_search_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

rig_add_gtest(trace_json_test LABEL unit
  SOURCES tests/trace_json_test.cpp
  LIBS rig_planner rig_json)
target_compile_options(trace_json_test PRIVATE -Wno-missing-field-initializers)

rig_add_gtest(plan_command_test LABEL unit
  SOURCES tests/plan_command_test.cpp
  LIBS rig_planner_sim)
target_compile_definitions(plan_command_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# Benchmark (not a test): incremental re-planning vs A* from scratch; see bench/.
add_executable(planner_bench bench/planner_bench.cpp)
target_link_libraries(planner_bench PRIVATE rig_planner rig_route_gen rig_cli)

# The rule learner of PAPER.md §3.2 (learner branch).
add_subdirectory(learn)

# Several robots on one route map: coordinated plans (fleet/README.md).
add_subdirectory(fleet)

# The live view against a Foxglove WebSocket client (CivetWeb's), over the §3.1 run.
rig_add_gtest(live_view_test LABEL unit
  SOURCES tests/live_view_test.cpp
  LIBS rig_live_view rig_planner_sim rig_console rig_foxglove rig_foxglove_server rig_civetweb rig_json)
target_compile_definitions(live_view_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
target_compile_options(live_view_test PRIVATE -Wno-missing-field-initializers)
