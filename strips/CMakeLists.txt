# strips: the STRIPS subset of PDDL (pddl.hpp) and its grounded world (strips.hpp), shared
# by the planning host (the learner plans over it) and the robot body (firmware_sim's
# manipulator world executes the true domain). No domain of the rig in it.
add_library(rig_strips pddl.cpp strips.cpp)
rig_public_headers(rig_strips)

rig_add_gtest(strips_test LABEL unit
  SOURCES tests/strips_test.cpp
  LIBS rig_strips)
target_compile_definitions(strips_test PRIVATE
  RIG_DOMAINS_DIR="${PROJECT_SOURCE_DIR}/planning_host/learn/domains")
