# The operator console: hub (threads meet), view (JSON), server (CivetWeb), the page (web/).
# Debian libcivetweb-dev. Found by hand: its CMake config also imports the civetweb server
# binary (package civetweb), which the rig does not need, and fails without it.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(rig_civetweb INTERFACE)
target_include_directories(rig_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(rig_civetweb INTERFACE ${CIVETWEB_LIBRARY})
find_package(nlohmann_json 3 REQUIRED)

add_library(rig_console console_hub.cpp console_view.cpp console_server.cpp console_token.cpp console_cli.cpp operator_client.cpp
                        truth_tail.cpp)
rig_public_headers(rig_console FOLDER planning_host/console)
target_link_libraries(rig_console PUBLIC rig_planner_link rig_cli Threads::Threads
                      PRIVATE rig_civetweb nlohmann_json::nlohmann_json)
target_compile_options(rig_console PRIVATE -Wno-missing-field-initializers)

rig_add_gtest(console_test LABEL unit
  SOURCES tests/operator_command_test.cpp tests/console_hub_test.cpp tests/console_view_test.cpp
          tests/console_server_test.cpp tests/operator_question_test.cpp tests/truth_tail_test.cpp
  LIBS rig_console rig_firmware_sim nlohmann_json::nlohmann_json)
target_compile_definitions(console_test PRIVATE RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps"
                          RIG_CONSOLE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
target_compile_options(console_test PRIVATE -Wno-missing-field-initializers)
# The page itself in headless Chromium, fed messages by hand (no rig): text from the
# planning host (a fleet robot's name) is drawn as text, never run as HTML.
add_test(NAME console_page_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/console_page_test.py)
set_tests_properties(console_page_test PROPERTIES LABELS unit TIMEOUT 120)
