# learn: learning a rule's applicability condition by experiment (PAPER.md §3.2).
add_library(rig_learn link_executor.cpp blocks.cpp world.cpp rules.cpp trace.cpp learner.cpp learn_cli.cpp
  bench_worlds.cpp blocks_domain.cpp executor_text.cpp strips_learner.cpp
  paper_executor.cpp pddl_worlds.cpp)
rig_public_headers(rig_learn)
# The blocks world is a second domain on the planner's PSS core (blocks_domain.hpp).
target_link_libraries(rig_learn PUBLIC rig_pss rig_link rig_strips PRIVATE rig_cli rig_json)

# Standalone front end for testing; the planning_host binary calls learn_main() too.
add_executable(planning_host_learn learn_main.cpp)
target_link_libraries(planning_host_learn PRIVATE rig_learn)

# Experiments needed for the general puton rule, 3..10 blocks, vs the exhaustive baseline.
add_executable(learn_bench bench/learn_bench.cpp)
target_link_libraries(learn_bench PRIVATE rig_learn rig_cli)
target_compile_definitions(learn_bench PRIVATE RIG_LEARN_DOMAINS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/domains")

rig_add_gtest(learn_test LABEL unit
  SOURCES tests/learn_test.cpp
  LIBS rig_learn)
target_compile_definitions(learn_test PRIVATE
  RIG_LEARN_WORLDS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/worlds")

rig_add_gtest(pddl_test LABEL unit
  SOURCES tests/pddl_test.cpp
  LIBS rig_learn)
target_compile_definitions(pddl_test PRIVATE
  RIG_LEARN_DOMAINS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/domains"
  RIG_LEARN_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests")

# The learner's experiments over the link (PROTOCOL.md §13), on the in-process bus with
# seeded loss, duplication and a restart of the executing end.
rig_add_gtest(link_executor_test LABEL unit
  SOURCES tests/link_executor_test.cpp
  LIBS rig_learn rig_link_inproc rig_manipulator rig_control_learn)
target_compile_definitions(link_executor_test PRIVATE
  RIG_LEARN_DOMAINS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/domains")

# Issue 28.2: the classic STRIPS benchmark (bench/domains), its generators and the
# independent checker; strips_bench writes the results, strips_bench_test runs a sample.
add_library(rig_learn_bench bench/checker.cpp bench/generators.cpp bench/run.cpp)
target_link_libraries(rig_learn_bench PUBLIC rig_learn rig_strips)
target_compile_definitions(rig_learn_bench PRIVATE
  RIG_LEARN_BENCH_DOMAINS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bench/domains")
add_executable(strips_bench bench/strips_bench.cpp)
target_link_libraries(strips_bench PRIVATE rig_learn_bench)
rig_add_gtest(strips_bench_test LABEL unit
  SOURCES tests/strips_bench_test.cpp
  LIBS rig_learn_bench)
