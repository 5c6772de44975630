/* qemu's mps2-an386 (Cortex-M4F): 4 MB of SSRAM at 0 for the code, 4 MB at 0x20000000 for data. */
MEMORY { CODE (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
         DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M }
INCLUDE mcu-sections.ld
