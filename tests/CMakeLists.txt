# tests: cross-host and SocketCAN tests (label can run on real SocketCAN: vcan/vxcan, inside
# tools/canvm where the kernel has none; label unit needs no CAN).

rig_add_gtest(python_can_interop_test LABEL unit
  SOURCES python_can_interop_test.cpp
  LIBS rig_link)
target_compile_definitions(python_can_interop_test PRIVATE RIG_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

rig_add_gtest(socketcan_transport_test LABEL can
  SOURCES socketcan_transport_test.cpp
  LIBS rig_link)
