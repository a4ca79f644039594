/* mps2-an386 (Cortex-M4 with FPU) as QEMU models it: 4 MiB ZBT SSRAM1 at 0x0 holds code and the
   vector table; 4 MiB SSRAM2/3 at 0x20000000 holds data. The firmware uses a small fraction of
   both (see docs/PERFORMANCE.md for `size`). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
