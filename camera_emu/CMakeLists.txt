# camera_emu: the on-board camera's renderer. The pinhole model it renders with is
# hal/camera_geometry.hpp (plain numbers, shared with the control host's row tables);
# motion blur, painting and the reference view use OpenCV (core, imgproc: not imgcodecs,
# whose 139 libraries slow every start in the VM), whose headers stay inside camera_emu.cpp.
# Frames are written as PNG by util/png_file.hpp.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_library(rig_camera_emu camera_emu.cpp)
rig_public_headers(rig_camera_emu)
target_link_libraries(rig_camera_emu PUBLIC rig_hal PRIVATE rig_png opencv_core opencv_imgproc)
target_include_directories(rig_camera_emu PRIVATE ${OpenCV_INCLUDE_DIRS})

rig_add_gtest(camera_emu_test LABEL unit
  SOURCES tests/camera_emu_test.cpp
  LIBS rig_camera_emu)
