/* The sections of both boards (their MEMORY in mps2-an386.ld and mps3-an547.ld). */
ENTRY(_start)
SECTIONS {
  .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) KEEP(*(.init)) KEEP(*(.fini))
            . = ALIGN(4); __init_array_start = .; KEEP(*(.init_array*)) __init_array_end = .;
            __preinit_array_start = .; __preinit_array_end = .;
            __fini_array_start = .; KEEP(*(.fini_array*)) __fini_array_end = .; } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  .data : { *(.data*) } > DATA  /* loaded in place: qemu writes each segment where it runs */
  .bss (NOLOAD) : { __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(8); __bss_end__ = .; } > DATA
  end = .; _end = .; __end__ = .;
  __stack_top = ORIGIN(DATA) + LENGTH(DATA);
  __stack = __stack_top;
}
