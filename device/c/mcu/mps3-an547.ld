/* qemu's mps3-an547 (Cortex-M55): its 512 KB of ITCM at 0, code below and data above, where
 * qemu's semihosting puts the stack and heap (rdimon reads them from the host). */
MEMORY { CODE (rwx) : ORIGIN = 0x00000000, LENGTH = 256K
         DATA (rwx) : ORIGIN = 0x00040000, LENGTH = 256K }
INCLUDE mcu-sections.ld
