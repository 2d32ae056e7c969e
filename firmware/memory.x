/* QEMU's MPS2 AN500 (Cortex-M7) and AN386 (Cortex-M4F): 4 MiB of code SSRAM at 0 (the
   "flash": code, the recorded loop) and 4 MiB of data SSRAM at 0x20000000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 4M
}
