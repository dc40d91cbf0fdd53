# camera_emu: the on-board camera. rig_camera_geometry is the plain-number pinhole model
# (no OpenCV; the control host links it for its row tables); rig_camera_emu renders frames
# with OpenCV, whose headers stay inside camera_emu.cpp.
add_library(rig_camera_geometry camera_geometry.cpp)
target_include_directories(rig_camera_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rig_camera_geometry PRIVATE Eigen3::Eigen)

add_library(rig_camera_emu camera_emu.cpp)
target_include_directories(rig_camera_emu PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rig_camera_emu PUBLIC rig_camera_geometry PRIVATE ${OpenCV_LIBS})
target_include_directories(rig_camera_emu PRIVATE ${OpenCV_INCLUDE_DIRS})

rig_add_gtest(camera_emu_test LABEL unit
  SOURCES tests/camera_emu_test.cpp
  LIBS rig_camera_emu)
