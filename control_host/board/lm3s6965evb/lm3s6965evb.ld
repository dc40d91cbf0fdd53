/* Linker script: the control-host firmware on the Stellaris LM3S6965 (lm3s6965evb).
 *
 * The chip has 256 KiB of flash at 0x00000000 and 64 KiB of SRAM at 0x20000000. The
 * regions below are the firmware's BUDGET (issue 27: <= 128 KiB of flash, <= 32 KiB of
 * RAM for everything), not the chip: an image that outgrows them fails to link.
 *
 * RAM, bottom up (see README.md for the map with numbers):
 *   .stack   the main stack, RIG_STACK_BYTES, at the very bottom: an overflow runs off the
 *            start of SRAM into unmapped space and faults (the fault handler records it)
 *            instead of silently overwriting .data
 *   .data    initialised variables (their initial values are copied from flash)
 *   .bss     zeroed variables: the executive, its camera frame, the console's ring ...
 *   (free)   up to the reset record; no heap: nothing may call malloc (see no_heap.cpp)
 *   reset record  RESET_RECORD_BYTES at the top of the budget, outside every section, so
 *            neither start-up nor the loader touches it: it survives a reset
 *
 * Flash above the image's budget: the configuration sector, CONFIG_SECTOR_BYTES at
 * 0x00020000, which the image only reads. The flashing tool writes it (here QEMU's
 * -device loader,file=config.bin,addr=0x20000; control_host mcu-config makes the file):
 * the control host's node id, start state and model map (control_host/firmware/
 * control_config.hpp). All 0xFF or zero, as erased or never written, reads as "no
 * configuration".
 */
ENTRY(Reset_Handler)

RIG_STACK_BYTES = 4096;
RESET_RECORD_BYTES = 64;
CONFIG_SECTOR_BYTES = 16K;

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 128K
  CONFIG (r)  : ORIGIN = 0x00020000, LENGTH = 16K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 32K - 64
  NOINIT (rw) : ORIGIN = 0x20000000 + 32K - 64, LENGTH = 64
}

/* The configuration sector: only its bounds, no section (the image never writes it). */
__config_sector = ORIGIN(CONFIG);
__config_sector_end = ORIGIN(CONFIG) + LENGTH(CONFIG);
ASSERT(LENGTH(CONFIG) == CONFIG_SECTOR_BYTES, "CONFIG must be the configuration sector")

/* The reset record: only its address, no section (the loader and start-up never write it). */
__reset_record = ORIGIN(NOINIT);
ASSERT(LENGTH(NOINIT) == RESET_RECORD_BYTES, "NOINIT must hold exactly the reset record")

SECTIONS
{
  .isr_vector ORIGIN(FLASH) :
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  /* Unwind tables: only libgcc's few, the firmware is built without exceptions. */
  .ARM.exidx :
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_bottom = .;
    . = . + RIG_STACK_BYTES;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  __ram_used_end = .;
  __flash_used_end = LOADADDR(.data) + SIZEOF(.data);
}

ASSERT(__stack_bottom == ORIGIN(RAM), "the stack must sit at the bottom of SRAM")
