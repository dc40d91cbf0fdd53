# tools: targets are added by the subsystem's own work.

find_package(nlohmann_json 3 REQUIRED)

# ---- link-can: link_demo, candecode, bench_link (scripts tools/candecode, tools/bench-link)
add_library(rig_link_tools STATIC link_print.cpp bench_support.cpp)
rig_public_headers(rig_link_tools)
target_link_libraries(rig_link_tools PUBLIC rig_link)
add_executable(link_demo link_demo.cpp)
target_link_libraries(link_demo PRIVATE rig_link_tools rig_cli)
add_executable(candecode candecode.cpp)
target_link_libraries(candecode PRIVATE rig_link rig_cli nlohmann_json::nlohmann_json)
add_executable(canflood canflood.cpp)
target_link_libraries(canflood PRIVATE rig_link rig_cli rig_json)
add_executable(canforge canforge.cpp)
target_link_libraries(canforge PRIVATE rig_link rig_cli nlohmann_json::nlohmann_json)
add_executable(bench_link bench_link.cpp)
target_link_libraries(bench_link PRIVATE rig_link_tools rig_cli rig_json Threads::Threads)
# The bench's bus-time formula against hand-computed CAN FD frame lengths.
rig_add_gtest(bench_support_test LABEL unit SOURCES tests/bench_support_test.cpp LIBS rig_link_tools)
# ---- end link-can

# ---- decoders for the ecosystem (issue 12): the Wireshark dissector and the DBC, held to
# candecode --json frame by frame on a committed log (real frames of a §3.1 run, the
# examples of PROTOCOL.md §3.5 and §11.4, and malformed frames of every kind), and each
# comparison shown to catch a decoder with one mistake (mutants.py). The can lane does the
# same on the log of a real run after the can lane (e2e_section31_faults; tools/check).
set(rig_decoder_tests ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/tests)
set(rig_decoder_sample ${rig_decoder_tests}/sample.candump.log)
set(rig_all_types ack,heartbeat,auth,action-request,action-assign,exec-report,cancel,cancel-confirm,resync-state,segment,block-ack,segment-data)
add_test(NAME Decoders.TsharkMatchesCandecode
  COMMAND /usr/bin/python3 ${rig_decoder_tests}/compare_decoders.py tshark --log ${rig_decoder_sample}
          --candecode $<TARGET_FILE:candecode> --lua ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua
          --expect-types ${rig_all_types})
add_test(NAME Decoders.DbcMatchesCandecode
  COMMAND /usr/bin/python3 ${rig_decoder_tests}/compare_decoders.py dbc --log ${rig_decoder_sample}
          --candecode $<TARGET_FILE:candecode> --dbc ${PROJECT_SOURCE_DIR}/link/rig.dbc
          --expect-types ${rig_all_types})
add_test(NAME Decoders.TsharkComparisonCatchesAWrongDissector
  COMMAND /usr/bin/python3 ${rig_decoder_tests}/mutants.py tshark --log ${rig_decoder_sample}
          --candecode $<TARGET_FILE:candecode> --file ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua)
add_test(NAME Decoders.DbcComparisonCatchesAWrongDbc
  COMMAND /usr/bin/python3 ${rig_decoder_tests}/mutants.py dbc --log ${rig_decoder_sample}
          --candecode $<TARGET_FILE:candecode> --file ${PROJECT_SOURCE_DIR}/link/rig.dbc)
# 3000 seeded random frames of the rig's id range (most with a valid CRC-8, so that the
# field checks are reached): every decode_frame() path, beyond what a run sends.
add_test(NAME Decoders.BothMatchCandecodeOnRandomFrames
  COMMAND sh -c "/usr/bin/python3 $0/random_frames.py --count 3000 --seed 1 --out $1 && /usr/bin/python3 $0/compare_decoders.py tshark --log $1 --candecode $2 --lua $3 && /usr/bin/python3 $0/compare_decoders.py dbc --log $1 --candecode $2 --dbc $4"
          ${rig_decoder_tests} ${CMAKE_CURRENT_BINARY_DIR}/decoders-random.candump.log $<TARGET_FILE:candecode>
          ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua ${PROJECT_SOURCE_DIR}/link/rig.dbc)
# The same with CAN FD frames among them (PROTOCOL.md §15: SegmentData up to 64 bytes, the
# other types at their classic lengths in FD frames, FD frames with and without BRS), and
# the FD length mutants of rig.lua, which must be caught on that log.
add_test(NAME Decoders.BothMatchCandecodeOnRandomFdFrames
  COMMAND sh -c "/usr/bin/python3 $0/random_frames.py --fd --count 3000 --seed 2 --out $1 && /usr/bin/python3 $0/compare_decoders.py tshark --log $1 --candecode $2 --lua $3 && /usr/bin/python3 $0/compare_decoders.py dbc --log $1 --candecode $2 --dbc $4"
          ${rig_decoder_tests} ${CMAKE_CURRENT_BINARY_DIR}/decoders-random-fd.candump.log $<TARGET_FILE:candecode>
          ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua ${PROJECT_SOURCE_DIR}/link/rig.dbc)
add_test(NAME Decoders.FdComparisonCatchesAWrongDissector
  COMMAND sh -c "/usr/bin/python3 $0/random_frames.py --fd --count 3000 --seed 2 --out $1 && /usr/bin/python3 $0/mutants.py tshark-fd --log $1 --candecode $2 --file $3"
          ${rig_decoder_tests} ${CMAKE_CURRENT_BINARY_DIR}/decoders-random-fd-mutants.candump.log $<TARGET_FILE:candecode>
          ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua)
# MACs: the first 700 frames of an authenticated §3.1 run with faults and that run's
# (throwaway) key: rig.lua checks every Auth frame as candecode --auth-key-file does.
add_test(NAME Decoders.TsharkChecksMacsAsCandecode
  COMMAND /usr/bin/python3 ${rig_decoder_tests}/compare_decoders.py tshark
          --log ${rig_decoder_tests}/auth-run.candump.log --key-file ${rig_decoder_tests}/auth-run.key
          --candecode $<TARGET_FILE:candecode> --lua ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua
          --expect-types ack,heartbeat,auth,action-request,action-assign)
add_test(NAME Decoders.MacComparisonCatchesAWrongCheck
  COMMAND /usr/bin/python3 ${rig_decoder_tests}/mutants.py tshark-mac
          --log ${rig_decoder_tests}/auth-run.candump.log --key-file ${rig_decoder_tests}/auth-run.key
          --candecode $<TARGET_FILE:candecode> --file ${CMAKE_CURRENT_SOURCE_DIR}/wireshark/rig.lua)
add_test(NAME Decoders.DbcIsWhatGenRigDbcWrites
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/gen-rig-dbc --check ${PROJECT_SOURCE_DIR}/link/rig.dbc)
set_tests_properties(Decoders.TsharkMatchesCandecode Decoders.DbcMatchesCandecode
  Decoders.BothMatchCandecodeOnRandomFrames Decoders.BothMatchCandecodeOnRandomFdFrames Decoders.TsharkChecksMacsAsCandecode
  Decoders.DbcIsWhatGenRigDbcWrites PROPERTIES LABELS unit)
# The mutant tests check the comparisons themselves (a broken dissector, MAC check or DBC
# must be caught); label `meta`: the sanitizer lane skips them, as they test Lua and DBC
# text, not the C++ it instruments (and cost it minutes under ASan).
set_tests_properties(Decoders.TsharkComparisonCatchesAWrongDissector Decoders.DbcComparisonCatchesAWrongDbc
  Decoders.MacComparisonCatchesAWrongCheck Decoders.FdComparisonCatchesAWrongDissector PROPERTIES LABELS "unit;meta")

# ---- integration: the picture of a run
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(render_run render_run.cpp)
target_link_libraries(render_run PRIVATE rig_route_cli nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_videoio rig_png rig_util)

# render_learn: the picture of a learning run's experiments (tools/demo --learn).
add_executable(render_learn render_learn.cpp)
target_link_libraries(render_learn PRIVATE rig_cli opencv_core opencv_imgproc rig_png)

# genmap: large seeded route maps (route/map_generator.hpp) as map files.
add_executable(genmap genmap.cpp)
target_link_libraries(genmap PRIVATE rig_route_gen rig_cli)

# render_run --video: the animation decodes with the frames and size asked for.
rig_add_gtest(render_run_video_test LABEL unit SOURCES tests/render_run_video_test.cpp LIBS opencv_core opencv_videoio)
target_compile_definitions(render_run_video_test PRIVATE RIG_RENDER_RUN="$<TARGET_FILE:render_run>"
                          RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
add_dependencies(render_run_video_test render_run)

# The campaign's shards (issue 32 item 1) without the rig: selection, the Kubernetes
# Indexed Job's index mapping, GNU parallel with --sshloginfile/--joblog/--resume-failed,
# merge, and the CTest shard tests (tools/tests/campaign_shard_test.py). The same on the
# rig: e2e_campaign_shards (label can).
add_test(NAME Campaign.ShardsMergeAndFanOuts
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/campaign_shard_test.py --build ${CMAKE_BINARY_DIR})
set_tests_properties(Campaign.ShardsMergeAndFanOuts PROPERTIES LABELS "unit;meta" TIMEOUT 300)
