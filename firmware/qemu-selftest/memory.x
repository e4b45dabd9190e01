/* ARM MPS2 AN386 (Cortex-M4) as QEMU models it: 4 MiB code SRAM at 0, 4 MiB data SRAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
