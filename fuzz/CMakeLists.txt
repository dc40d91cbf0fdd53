# fuzz: one libFuzzer target per parser of untrusted input (see README.md). Each target is
# one source file defining LLVMFuzzerTestOneInput; it is built twice:
#   fuzz_<name>    the libFuzzer binary (RIG_FUZZ=ON, clang; ASan + UBSan via RIG_SANITIZE)
#   replay_<name>  the same harness behind replay_main.cpp, in every build: the unit test
#                  fuzz_replay_<name> feeds it the committed corpus and every input a
#                  campaign found (regressions/<name>/), so a fixed crash stays fixed.
set(RIG_FUZZ_TARGETS)
function(rig_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(replay_${name} fuzz_${name}.cpp replay_main.cpp)
  target_link_libraries(replay_${name} PRIVATE ${ARG_LIBS})
  rig_own_headers(replay_${name})
  target_compile_definitions(replay_${name} PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
  target_compile_options(replay_${name} PRIVATE -Wno-missing-field-initializers)
  add_test(NAME fuzz_replay_${name}
           COMMAND replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit)
  if(RIG_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
    rig_own_headers(fuzz_${name})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(fuzz_${name} PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
    target_compile_options(fuzz_${name} PRIVATE -Wno-missing-field-initializers)
  endif()
endfunction()

rig_add_fuzzer(decode_frame LIBS rig_link)
rig_add_fuzzer(reassembly LIBS rig_link)
rig_add_fuzzer(session LIBS rig_link)
rig_add_fuzzer(session_auth LIBS rig_link)
rig_add_fuzzer(candump LIBS rig_link)
rig_add_fuzzer(route_map LIBS rig_route)
rig_add_fuzzer(history_map LIBS rig_planner)
rig_add_fuzzer(journal LIBS rig_planner_link)
rig_add_fuzzer(core_memory LIBS rig_control_link)
rig_add_fuzzer(world_overlay LIBS rig_firmware_sim)
rig_add_fuzzer(learn_world LIBS rig_learn)
rig_add_fuzzer(pddl LIBS rig_learn)
rig_add_fuzzer(learn_wire LIBS rig_link)
rig_add_fuzzer(operator_command LIBS rig_planner_link)
rig_add_fuzzer(truth_file LIBS rig_console)
rig_add_fuzzer(mcap LIBS rig_mcap)
