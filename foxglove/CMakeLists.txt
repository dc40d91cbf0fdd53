# foxglove: what run.mcap (record/) and the live view (planning_host serve --foxglove, record's
# run_mcap --foxglove) have in common (issue 31): the Foxglove schemas, the payloads of the
# planner's streams, and the Foxglove WebSocket server on CivetWeb (rig_civetweb, the operator
# console's server, planning_host/console/CMakeLists.txt). Below planning_host and record.
find_package(nlohmann_json 3 REQUIRED)
add_library(rig_foxglove STATIC foxglove_schemas.cpp planner_streams.cpp)
rig_public_headers(rig_foxglove)
target_link_libraries(rig_foxglove PUBLIC rig_link rig_route nlohmann_json::nlohmann_json)

add_library(rig_foxglove_server STATIC foxglove_server.cpp)
rig_public_headers(rig_foxglove_server)
target_link_libraries(rig_foxglove_server PUBLIC rig_util PRIVATE rig_civetweb nlohmann_json::nlohmann_json Threads::Threads)
target_compile_options(rig_foxglove_server PRIVATE -Wno-missing-field-initializers)
