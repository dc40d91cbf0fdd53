# util: low-level pieces with no domain in them, for every host, the link and the tools.
# rig_cli is the one option parser of every command (util/cli.hpp over Debian's CLI11),
# with the commands' named exit statuses (exit_status.hpp).
add_library(rig_cli INTERFACE)
rig_public_headers(rig_cli)
target_link_libraries(rig_cli INTERFACE CLI11::CLI11)

# rig_util: FixedRing (fixed_ring.hpp) and TextLine (text_line.hpp), no heap, for the
# real-time paths and the firmware; log_sink.hpp, where the control host's log lines go;
# stop_signal.hpp, the SIGTERM/SIGINT flag of every command; constant_time.hpp, the one
# credential comparison (the console's token, the live view's).
add_library(rig_util STATIC text_line.cpp)
rig_public_headers(rig_util)

rig_add_gtest(fixed_ring_test LABEL unit
  SOURCES tests/fixed_ring_test.cpp
  LIBS rig_util)

rig_add_gtest(text_line_test LABEL unit
  SOURCES tests/text_line_test.cpp
  LIBS rig_util)

rig_add_gtest(exit_status_test LABEL unit
  SOURCES tests/exit_status_test.cpp
  LIBS rig_cli)

rig_add_gtest(stop_signal_test LABEL unit
  SOURCES tests/stop_signal_test.cpp
  LIBS rig_util)

# rig_png: write_png (png_file.hpp) over Debian's libpng16, for camera frames and run.png.
find_package(PNG REQUIRED)
add_library(rig_png png_file.cpp)
rig_public_headers(rig_png)
target_link_libraries(rig_png PRIVATE PNG::PNG)

rig_add_gtest(png_file_test LABEL unit
  SOURCES tests/png_file_test.cpp
  LIBS rig_png PNG::PNG)

# rig_json: json_text.hpp, how the rig's JSON documents (traces, run reports, statistics)
# are built (nlohmann's ordered_json, Debian's nlohmann-json3-dev) and made text. Only for
# the commands and the planner: the real-time code links no JSON. Without nlohmann the
# layers below the hosts still configure and build.
find_package(nlohmann_json 3 QUIET)
if(nlohmann_json_FOUND)
  add_library(rig_json INTERFACE)
  rig_public_headers(rig_json)
  target_link_libraries(rig_json INTERFACE nlohmann_json::nlohmann_json)

  rig_add_gtest(json_text_test LABEL unit
    SOURCES tests/json_text_test.cpp
    LIBS rig_json)
endif()
