# The control-host firmware, seen from the Linux build (issue 27; the image itself is built
# by the RIG_TARGET=mcu configuration, control_host/board/).
#
# firmware_reference: the firmware's bench (bench.cpp) on Linux, the reference its QEMU run
# is held against. The tests below configure and build the image in build/firmware-arm
# with cmake/arm-none-eabi-cortex-m3.cmake, check its memory budget from the ELF and the
# map, prove the no-heap guard, and run it in qemu-system-arm -M lm3s6965evb. They need
# gcc-arm-none-eabi, newlib and qemu-system-arm, which tools/install-deps installs: a
# missing tool FAILS them, it never skips them.
add_executable(firmware_reference reference_main.cpp bench.cpp)
target_link_libraries(firmware_reference PRIVATE rig_control rig_link rig_siphash)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(firmware_test ${CMAKE_CURRENT_SOURCE_DIR}/tests/firmware_test.py)
set(firmware_args --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR}/firmware-arm)

add_test(NAME mcu_image_build
  COMMAND ${Python3_EXECUTABLE} ${firmware_test} ${firmware_args} build)
set_tests_properties(mcu_image_build PROPERTIES LABELS unit TIMEOUT 900
  FIXTURES_SETUP mcu_image)

add_test(NAME mcu_image_budget
  COMMAND ${Python3_EXECUTABLE} ${firmware_test} ${firmware_args} budget)
add_test(NAME mcu_no_heap_guard
  COMMAND ${Python3_EXECUTABLE} ${firmware_test} ${firmware_args} no-heap)
add_test(NAME mcu_qemu_bench
  COMMAND ${Python3_EXECUTABLE} ${firmware_test} ${firmware_args} bench
    --reference $<TARGET_FILE:firmware_reference>)
add_test(NAME mcu_qemu_resets
  COMMAND ${Python3_EXECUTABLE} ${firmware_test} ${firmware_args} resets)
# The control host image against a real robot process: configuration sector, robot port,
# resume from the port's battery-backed RAM after SIGKILL of QEMU.
add_test(NAME mcu_control_host_resume
  COMMAND ${Python3_EXECUTABLE} ${firmware_test} ${firmware_args} resume
    --robot $<TARGET_FILE:robot> --control-host $<TARGET_FILE:control_host>)
set_tests_properties(mcu_image_budget mcu_no_heap_guard mcu_qemu_bench
  mcu_qemu_resets mcu_control_host_resume PROPERTIES LABELS unit TIMEOUT 900 FIXTURES_REQUIRED mcu_image)
# One nested build at a time: the no-heap probes build in the same tree as the image.
set_tests_properties(mcu_image_build mcu_no_heap_guard PROPERTIES
  RESOURCE_LOCK firmware_arm_tree)
