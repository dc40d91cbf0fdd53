# record: every run as an MCAP file (issue 31). rig_mcap is the writer (and the reader
# that checks what it wrote); run_mcap turns a finished run's artefacts into run.mcap.
find_package(ZLIB REQUIRED)  # Debian zlib1g-dev: the CRC-32 MCAP specifies
add_library(rig_mcap STATIC mcap_writer.cpp mcap_reader.cpp)
rig_public_headers(rig_mcap)
target_link_libraries(rig_mcap PUBLIC ZLIB::ZLIB)

rig_add_gtest(mcap_test LABEL unit SOURCES tests/mcap_test.cpp LIBS rig_mcap)

find_package(nlohmann_json 3 REQUIRED)
add_library(rig_run_recording STATIC foxglove_schemas.cpp run_sources.cpp run_recording.cpp)
rig_public_headers(rig_run_recording)
target_link_libraries(rig_run_recording PUBLIC rig_mcap rig_link rig_firmware_sim rig_camera_emu rig_route
                      nlohmann_json::nlohmann_json)
add_executable(run_mcap run_mcap.cpp)
target_link_libraries(run_mcap PRIVATE rig_run_recording rig_route_cli rig_cli rig_util)
