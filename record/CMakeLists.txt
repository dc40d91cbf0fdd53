# record: every run as an MCAP file (issue 31). rig_mcap is the writer (and the reader
# that checks what it wrote); run_mcap turns a finished run's artefacts into run.mcap.
find_package(ZLIB REQUIRED)  # Debian zlib1g-dev: the CRC-32 MCAP specifies
add_library(rig_mcap STATIC mcap_writer.cpp mcap_reader.cpp)
rig_public_headers(rig_mcap)
target_link_libraries(rig_mcap PUBLIC ZLIB::ZLIB)

rig_add_gtest(mcap_test LABEL unit SOURCES tests/mcap_test.cpp LIBS rig_mcap)

find_package(nlohmann_json 3 REQUIRED)
add_library(rig_run_recording STATIC run_sources.cpp run_recording.cpp)
# run_mcap --foxglove: a run's files followed live, on the Foxglove server (foxglove/).
add_library(rig_run_live STATIC live_follow.cpp)
rig_public_headers(rig_run_live)
target_link_libraries(rig_run_live PUBLIC rig_run_recording rig_foxglove_server)
rig_public_headers(rig_run_recording)
target_link_libraries(rig_run_recording PUBLIC rig_foxglove rig_mcap rig_link rig_firmware_sim rig_camera_emu rig_route
                      nlohmann_json::nlohmann_json)
add_executable(run_mcap run_mcap.cpp)
target_link_libraries(run_mcap PRIVATE rig_run_recording rig_run_live rig_route_cli rig_cli rig_util)

# run.mcap of a real §3.1 run (tests/run-section31/) held to that run's files.
set(rig_record_fixture ${CMAKE_CURRENT_SOURCE_DIR}/tests/run-section31)
rig_add_gtest(run_recording_test LABEL unit SOURCES tests/run_recording_test.cpp LIBS rig_run_recording)
target_compile_definitions(run_recording_test PRIVATE RIG_RECORD_FIXTURE="${rig_record_fixture}"
                           RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
# The same file read by MCAP's own reader, @mcap/core (npm; tools/install-deps installs it
# into record/tests/node_modules), under node: channels, schemas, CRCs, the summary, and
# /can/frames equal to candump.log frame for frame. No node or no @mcap/core fails the test.
set(rig_record_topics /map,/routes,/deq,/belief/pose,/estimate/poses,/truth/pose,/tf,/camera/image,/log,/can/frames)
add_test(NAME Record.McapCoreReadsRunMcap
  COMMAND sh -c "$0 --run $1 --map $2 --block 7,9 --out $3 && node $4/check_mcap.mjs --mcap $3 --candump $1/candump.log --topics $5 --min-chunks 2"
          $<TARGET_FILE:run_mcap> ${rig_record_fixture} ${PROJECT_SOURCE_DIR}/maps/etl1975.map
          ${CMAKE_CURRENT_BINARY_DIR}/section31.mcap ${CMAKE_CURRENT_SOURCE_DIR}/tests ${rig_record_topics})
# The check itself must catch a recording that is not the log: one data byte of one frame
# changed in the log it is compared with, and one channel too many asked for.
add_test(NAME Record.McapCheckCatchesAWrongFrame
  COMMAND sh -c "$0 --run $1 --map $2 --block 7,9 --out $3.mcap && sed '100s/#\\(.\\)/#F/' $1/candump.log > $3.log && ! cmp -s $1/candump.log $3.log && node $4/check_mcap.mjs --mcap $3.mcap --candump $3.log --topics $5 > $3.out; test $? = 1 && grep -q '1 CAN messages differ' $3.out && ! node $4/check_mcap.mjs --mcap $3.mcap --candump $1/candump.log --topics $5,/extra"
          $<TARGET_FILE:run_mcap> ${rig_record_fixture} ${PROJECT_SOURCE_DIR}/maps/etl1975.map
          ${CMAKE_CURRENT_BINARY_DIR}/wrong-frame ${CMAKE_CURRENT_SOURCE_DIR}/tests ${rig_record_topics})
set_tests_properties(Record.McapCoreReadsRunMcap PROPERTIES LABELS unit)
# Label meta as well (tools/check): it tests the JavaScript check, not the C++ the sanitizer
# lane instruments.
set_tests_properties(Record.McapCheckCatchesAWrongFrame PROPERTIES LABELS "unit;meta")
# The README's page (record/viewer/) in headless Chromium over the same recording: the
# counts it reads with @mcap/core in the browser equal the run's truth entries and frames.
add_test(NAME Record.ViewerPageReadsRunMcap
  COMMAND sh -c "$0 --run $1 --map $2 --block 7,9 --out $3 && /usr/bin/python3 $4/viewer_page.py --mcap $3 --expect /truth/pose=$(grep -vc '^#' $1/truth.log) --expect /tf=$(grep -vc '^#' $1/truth.log) --expect /can/frames=$(wc -l < $1/candump.log) --expect /map=1"
          $<TARGET_FILE:run_mcap> ${rig_record_fixture} ${PROJECT_SOURCE_DIR}/maps/etl1975.map
          ${CMAKE_CURRENT_BINARY_DIR}/viewer.mcap ${CMAKE_CURRENT_SOURCE_DIR}/tests)
# meta too: Chromium under the sanitizer lane would test the browser, not the C++.
set_tests_properties(Record.ViewerPageReadsRunMcap PROPERTIES LABELS "unit;meta")
# The live view: run_mcap --foxglove against a Foxglove WebSocket client in headless
# Chromium, fed the §3.1 run's candump.log as candump would write it (tests/live_view.py).
add_test(NAME Record.LiveViewServesTheRun
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/live_view.py --run-mcap $<TARGET_FILE:run_mcap>
          --map ${PROJECT_SOURCE_DIR}/maps/etl1975.map --candump ${rig_record_fixture}/candump.log)
set_tests_properties(Record.LiveViewServesTheRun PROPERTIES LABELS unit TIMEOUT 300)
