/*
 * What a C firmware adds around antisway.h on QEMU's mps2-an386 (a Cortex-M4F): the vector
 * table, a reset handler that turns the FPU on before newlib's start-up code (rdimon's crt0,
 * which sets up the C library over semihosting and calls main with the arguments QEMU was
 * given), a fault handler, and the library's antisway_panic. malloc, calloc and free are
 * newlib's. Used with tests/c/closed_loop.c unchanged (crates/antisway-ffi/tests/board_c.rs).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

extern void _start(void);    /* newlib's crt0 */
extern uint32_t __stack;     /* mps2-an386.ld: the top of RAM */

/* The Cortex-M4F's coprocessor access control: CP10 and CP11 (the FPU) full access. */
#define CPACR (*(volatile uint32_t *)0xE000ED88u)

void board_reset(void) {
    CPACR |= 0xFu << 20;
    __asm volatile("dsb\n\tisb");
    _start();
    for (;;) {
    }
}

/* A fault is a bug here: say so and end the emulation with a failure. */
static void board_fault(void) {
    fputs("board: fault\n", stderr);
    _Exit(3);
}

/* The library's hook on a bug inside it (antisway.h): stop, do not return. */
void antisway_panic(void) {
    fputs("board: antisway_panic\n", stderr);
    _Exit(4);
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&__stack, /* initial stack pointer */
    board_reset,                         /* reset */
    board_fault,                         /* NMI */
    board_fault,                         /* hard fault */
    board_fault,                         /* memory management fault */
    board_fault,                         /* bus fault */
    board_fault,                         /* usage fault */
};
