# route: the route domain shared by both hosts (see route.hpp, route_map.hpp).
add_library(rig_route route.cpp route_map.cpp route_map_text.cpp)
rig_public_headers(rig_route)

rig_add_gtest(route_test LABEL unit
  SOURCES tests/route_test.cpp
  LIBS rig_route)
target_compile_definitions(route_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")

# Route values (states, cells) on a command line: route_cli.hpp over util/cli.hpp.
add_library(rig_route_cli INTERFACE)
target_link_libraries(rig_route_cli INTERFACE rig_route rig_cli)

# Seeded large maps for the planner's tests and benchmarks.
add_library(rig_route_gen map_generator.cpp)
target_link_libraries(rig_route_gen PUBLIC rig_route)

rig_add_gtest(map_generator_test LABEL unit
  SOURCES tests/map_generator_test.cpp
  LIBS rig_route_gen)
