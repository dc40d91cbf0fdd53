# link: the data channel between the planning host and the control hosts.
# Protocol core (codec, segmentation, session, in-process test bus): see PROTOCOL.md.
add_library(rig_link
  auth.cpp
  auth_mac.cpp
  can_id.cpp
  crc.cpp
  describe.cpp
  learn_wire.cpp
  messages.cpp
  segment.cpp
  session.cpp
  slcan.cpp
  slcan_transport.cpp
)
rig_public_headers(rig_link)
# libsodium (Debian libsodium-dev): SipHash-2-4 for the frame MACs and constant-time compare.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
target_link_libraries(rig_link PUBLIC rig_route rig_util PRIVATE PkgConfig::SODIUM rig_siphash)

# ---- link-can: SocketCAN transport, candump -L log, endpoint loop
target_sources(rig_link PRIVATE socketcan_transport.cpp candump_log.cpp endpoint_loop.cpp host_link.cpp link_thread.cpp
  relay_listener.cpp serial_stream.cpp)
# LinkThread (the planning host's session on a thread of its own) needs the thread library.
find_package(Threads REQUIRED)
target_link_libraries(rig_link PUBLIC Threads::Threads)
rig_add_gtest(candump_log_test LABEL unit
  SOURCES tests/candump_log_test.cpp
  LIBS rig_link)
rig_add_gtest(endpoint_loop_test LABEL unit
  SOURCES tests/endpoint_loop_test.cpp
  LIBS rig_link)
# ---- end link-can

# SipHash-2-4 written out freestanding (no libsodium, no heap) for the firmware control host
# (issue 27; control_host/board/ builds it for the Cortex-M3), held against libsodium here.
add_library(rig_siphash siphash.cpp)
rig_public_headers(rig_siphash)
rig_add_gtest(siphash_test LABEL unit
  SOURCES tests/siphash_test.cpp
  LIBS rig_siphash PkgConfig::SODIUM)

# slcan (Lawicel) adapter side: codec, adapter, and a conversation with python-can's slcan
# interface on a pty (Debian python3-can, run as /usr/bin/python3).
rig_add_gtest(slcan_test LABEL unit
  SOURCES tests/slcan_test.cpp
  LIBS rig_link)
target_compile_definitions(slcan_test PRIVATE RIG_LINK_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests")

# The in-process bus with seeded faults: for unit tests only (never linked into the hosts).
add_library(rig_link_inproc inproc_bus.cpp)
target_link_libraries(rig_link_inproc PUBLIC rig_link)

rig_add_gtest(link_codec_test LABEL unit
  SOURCES tests/codec_test.cpp tests/segment_test.cpp tests/rto_test.cpp
  LIBS rig_link)
# The MAC framing against libsodium called directly from PROTOCOL.md §11's byte layout.
rig_add_gtest(link_auth_test LABEL unit
  SOURCES tests/auth_test.cpp
  LIBS rig_link rig_link_inproc PkgConfig::SODIUM)
target_compile_definitions(link_auth_test PRIVATE RIG_PROTOCOL_MD="${CMAKE_CURRENT_SOURCE_DIR}/PROTOCOL.md")
# The epoch counter's durability: every fsync(2) of rig_link seen through -Wl,--wrap=fsync.
rig_add_gtest(link_auth_durability_test LABEL unit
  SOURCES tests/auth_durability_test.cpp
  LIBS rig_link)
target_link_options(link_auth_durability_test PRIVATE -Wl,--wrap=fsync)
rig_add_gtest(link_session_test LABEL unit
  SOURCES tests/session_test.cpp tests/inproc_bus_test.cpp
  LIBS rig_link rig_link_inproc)
target_compile_definitions(link_session_test PRIVATE RIG_PROTOCOL_MD="${CMAKE_CURRENT_SOURCE_DIR}/PROTOCOL.md")
# PROTOCOL.md is the oracle: its examples (§3.5) byte for byte.
rig_add_gtest(protocol_examples_test LABEL unit
  SOURCES tests/protocol_examples_test.cpp
  LIBS rig_link)
target_compile_definitions(protocol_examples_test PRIVATE RIG_PROTOCOL_MD="${CMAKE_CURRENT_SOURCE_DIR}/PROTOCOL.md")
# Own binary: it replaces global operator new to count allocations.
rig_add_gtest(link_alloc_test LABEL unit
  SOURCES tests/session_alloc_test.cpp
  LIBS rig_link)

# ---- FleetLink: the planner's sessions with up to 15 control hosts on one interface
target_sources(rig_link PRIVATE fleet_link.cpp)
rig_add_gtest(fleet_link_test LABEL unit
  SOURCES tests/fleet_link_test.cpp
  LIBS rig_link rig_link_inproc)
