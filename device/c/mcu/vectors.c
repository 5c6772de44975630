/* The least a Cortex-M needs to start the host harness under qemu (issue 67): a vector table
 * at the board's reset address holding the stack's top and a reset handler that turns the
 * floating-point unit on (CPACR: a hard-float build may use its registers) before newlib's
 * rdimon start-up (_start: bss, the semihosted heap and stack, argc and argv from the host),
 * whose semihosting calls reach the host's files. */
extern void _start(void);
extern void __stack_top(void); /* a linker symbol: only its address, the stack's top, is read */

static void reset(void) {
    *(volatile unsigned *)0xE000ED88u |= 0xFu << 20; /* CP10 and CP11: full access */
    __asm volatile("dsb\n\tisb");
    _start();
}

__attribute__((section(".vectors"), used)) static void (*const vectors[2])(void) = {__stack_top, reset};
