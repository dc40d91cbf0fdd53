# planning_host: the MELCOM 7500 side — PSS planner (pss/, domain-independent), the route
# domain planner with DEQ_P/DEQ_E, history map and re-planning, and the planning_host CLI.

# The PSS core is header-only and domain-independent (the learner's blocks world uses it too).
add_library(rig_pss INTERFACE)
target_include_directories(rig_pss INTERFACE ${PROJECT_SOURCE_DIR})

rig_add_gtest(pss_test LABEL unit
  SOURCES pss/tests/pss_test.cpp
  LIBS rig_pss)
