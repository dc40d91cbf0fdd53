# hal: the robot's hardware as the control host sees it, in one neutral place below both
# the executive and the simulated body: the port interface (hardware_port.hpp), its wire
# protocol between processes (port_wire.hpp) and the camera's pinhole model
# (camera_geometry.hpp, plain numbers; the renderer in camera_emu/ builds on it). No
# OpenCV and no simulator here: the control host links this and nothing of the robot.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(rig_hal camera_geometry.cpp local_socket.cpp arm_wire.cpp)
rig_public_headers(rig_hal)
target_link_libraries(rig_hal PUBLIC rig_route PRIVATE Eigen3::Eigen)
