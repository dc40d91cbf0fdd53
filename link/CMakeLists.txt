# link: targets are added by the subsystem's own work.

# ---- link-can: SocketCAN transport, candump -L log (socketcan_transport.hpp, candump_log.hpp)
if(NOT TARGET rig_link)  # the protocol core defines rig_link; this keeps the block standalone
  add_library(rig_link)
  target_include_directories(rig_link PUBLIC ${PROJECT_SOURCE_DIR})
endif()
target_sources(rig_link PRIVATE socketcan_transport.cpp candump_log.cpp)
rig_add_gtest(candump_log_test LABEL unit
  SOURCES tests/candump_log_test.cpp
  LIBS rig_link)
# ---- end link-can
