# Board support of the Stellaris LM3S6965EVB (QEMU -M lm3s6965evb) and the firmware image.
# See README.md here for the board choice, the memory map and how to run it.
set(top ${PROJECT_SOURCE_DIR})
set(linker_script ${CMAKE_CURRENT_SOURCE_DIR}/lm3s6965evb.ld)

# Start-up, drivers and the no-heap guard, as objects: the vector table and the handlers
# are reached from the reset vector, not by a symbol a library search would follow.
add_library(rig_board OBJECT startup.cpp board.cpp no_heap.cpp)
target_link_libraries(rig_board PUBLIC rig_mcu_portable)

# rig_link_image(<target>): links <target> as an image of this board: its linker script,
# the map file beside the ELF, the budget regions' usage printed.
function(rig_link_image target)
  target_link_libraries(${target} PRIVATE rig_board)
  set_target_properties(${target} PROPERTIES SUFFIX .elf LINK_DEPENDS ${linker_script})
  target_link_options(${target} PRIVATE -T${linker_script}
    -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map -Wl,--print-memory-usage)
endfunction()

add_executable(rig_firmware ${top}/control_host/firmware/firmware_main.cpp)
target_link_libraries(rig_firmware PRIVATE rig_mcu_bench)
rig_link_image(rig_firmware)
add_custom_command(TARGET rig_firmware POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:rig_firmware> $<TARGET_FILE_DIR:rig_firmware>/rig_firmware.bin
  COMMAND ${CMAKE_SIZE} -A -x $<TARGET_FILE:rig_firmware>
  VERBATIM)

# The control host itself (control_host/firmware/control_main.cpp): what a robot's board
# runs — the executive, the link over slcan (UART1), the robot over UART2.
add_executable(rig_control_host ${top}/control_host/firmware/control_main.cpp)
target_link_libraries(rig_control_host PRIVATE rig_mcu_control)
rig_link_image(rig_control_host)
add_custom_command(TARGET rig_control_host POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:rig_control_host> $<TARGET_FILE_DIR:rig_control_host>/rig_control_host.bin
  COMMAND ${CMAKE_SIZE} -A -x $<TARGET_FILE:rig_control_host>
  VERBATIM)

# The no-heap guard's own test: each of these programs reaches the heap by another path and
# must FAIL to link (control_host/firmware/tests/firmware_test.py builds them one by one).
foreach(probe malloc new printf)
  add_executable(no_heap_probe_${probe} EXCLUDE_FROM_ALL
    ${top}/control_host/firmware/tests/no_heap_probe_${probe}.cpp)
  rig_link_image(no_heap_probe_${probe})
endforeach()
# ... and this one, the same programs' skeleton without the allocation, must link (so the
# failures above are the guard's, not a broken probe).
add_executable(no_heap_probe_none EXCLUDE_FROM_ALL ${top}/control_host/firmware/tests/no_heap_probe_none.cpp)
rig_link_image(no_heap_probe_none)
