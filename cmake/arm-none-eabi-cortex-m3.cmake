# CMake toolchain file: the control host as bare-metal firmware for an Arm Cortex-M3 with
# Debian's gcc-arm-none-eabi and newlib (libnewlib-arm-none-eabi,
# libstdc++-arm-none-eabi-newlib; tools/install-deps installs them). Selecting it selects
# the target: RIG_TARGET=mcu builds only the portable control-host code and the board
# support of RIG_BOARD (control_host/board/<board>/), nothing of the Linux hosts.
#
#   cmake -S . -B build-arm -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi-cortex-m3.cmake
#   cmake --build build-arm
#
# The image is control_host/board/<board>/ rig_firmware.elf (and .bin, .map) in the build
# tree; control_host/board/lm3s6965evb/README.md tells how to run it under QEMU.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(RIG_TARGET mcu CACHE STRING "What to build: host (Linux) or mcu (bare-metal firmware)" FORCE)
set(RIG_BOARD lm3s6965evb CACHE STRING "Board support folder under control_host/board/")

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy)
set(CMAKE_SIZE arm-none-eabi-size)
# A bare-metal link needs the board's linker script: configure-time checks build libraries.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Cortex-M3: Thumb-2, no FPU (float and double in software). Every function and object in
# its own section, so --gc-sections keeps only what is reached. No exceptions, no RTTI, no
# thread-safe statics (one thread of control; interrupts never construct statics), no
# atexit registration of destructors (firmware never returns from main).
set(RIG_MCU_CPU_FLAGS "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft")
set(CMAKE_C_FLAGS_INIT "${RIG_MCU_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${RIG_MCU_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${RIG_MCU_CPU_FLAGS}")
# newlib-nano (smaller stdio and malloc; neither is reachable in the image: the board's
# no-heap guard fails the link if one is) and no start files: the board's Reset_Handler is
# the entry point.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${RIG_MCU_CPU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections")

# Only the cross tools' own headers and libraries; programs (python3, qemu) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
