# util: low-level pieces with no domain in them, for every host, the link and the tools.
# rig_cli is the one option parser of every command (util/cli.hpp over Debian's CLI11).
add_library(rig_cli INTERFACE)
rig_public_headers(rig_cli)
target_link_libraries(rig_cli INTERFACE CLI11::CLI11)

# rig_util: FixedRing (fixed_ring.hpp), header-only; no heap, for the real-time paths.
add_library(rig_util INTERFACE)
rig_public_headers(rig_util)

rig_add_gtest(fixed_ring_test LABEL unit
  SOURCES tests/fixed_ring_test.cpp
  LIBS rig_util)
