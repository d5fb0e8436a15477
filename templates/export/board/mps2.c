/* mps2.c: startup and board.h for QEMU's Arm MPS2 boards, mps2-an386 (Cortex-M4F) and mps2-an500
 * (Cortex-M7), run as
 *
 *     qemu-system-arm -M mps2-an500 -nographic -semihosting-config enable=on,target=native \
 *                     -icount shift=0 -kernel build/mps2-an500/example.elf
 *
 * Part of a `hybridgen export`. What it does, in order, from reset: enables the FPU, copies .data
 * from its load address, zeroes .bss, paints the stack, opens newlib's semihosting streams (printf
 * goes to the host's terminal), calls main and passes its status to exit (QEMU exits with it).
 *
 * The clock: CMSDK APB timer 0 (0x40000000), a 32-bit down counter at the boards' 25 MHz peripheral
 * clock. With `-icount shift=0` QEMU's virtual time advances exactly 1 ns per instruction, so one
 * tick is 40 instructions: a loop of 20,000,000 instructions reads 500,000 ticks on both boards.
 * The Cortex-M's own cycle counter (DWT CYCCNT) is not modelled by QEMU, and semihosting's
 * SYS_ELAPSED reads the host's clock, not the virtual one.
 *
 * The stack: every word between __StackLimit and the stack pointer is painted with STACK_PATTERN;
 * the deepest word that lost it is the high-water mark. */
#include <stdint.h>
#include <stdlib.h>

#include "board.h"

/* Symbols of board/mps2.ld. */
extern uint32_t __etext, __data_start__, __data_end__, __bss_start__, __bss_end__;
extern uint32_t __StackLimit, __StackTop, __HeapLimit;
/* newlib's semihosting library (librdimon): the heap's upper bound read by its _sbrk, and the
 * set-up of stdin, stdout and stderr that its own start-up code would call. */
extern uint32_t __heap_limit;
extern void initialise_monitor_handles(void);

int main(void);
void Reset_Handler(void);
void Fault_Handler(void);
void _init(void);
void _fini(void);
/* The exception handlers: each Fault_Handler unless the program defines its own (CMSIS's names). */
void NMI_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void HardFault_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void MemManage_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void BusFault_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void UsageFault_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void SVC_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void DebugMon_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void PendSV_Handler(void) __attribute__((weak, alias("Fault_Handler")));
void SysTick_Handler(void) __attribute__((weak, alias("Fault_Handler")));
/* Called at the end of board_init when the program defines it (a sampling profiler, say). */
void board_init_hook(void) __attribute__((weak));

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)   /* coprocessor access control */
#define TIMER0 ((volatile uint32_t *)0x40000000u)       /* CMSDK APB timer 0: CTRL, VALUE, RELOAD */
#define TIMER_CTRL 0
#define TIMER_VALUE 1
#define TIMER_RELOAD 2
#define INSTRUCTIONS_PER_TICK 40u   /* 1 ns of virtual time per instruction / 25 MHz */
#define STACK_PATTERN 0xC5AC5AC5u
#define SEMIHOST_WRITE0 0x04        /* print a NUL-terminated string on the host */
#define SEMIHOST_EXIT 0x18          /* stop: QEMU exits, status 1 for this reason */
#define ADP_STOPPED_RUNTIME_ERROR 0x20023u

/* The vector table, at address 0 (board/mps2.ld puts .vectors first): the initial stack pointer,
 * the reset handler, and the exceptions (by default each reported on the host, and QEMU stops). */
typedef struct {
    void *initial_sp;
    void (*handler[15])(void);
} vector_table;

__attribute__((section(".vectors"), used)) static const vector_table vectors = {
    &__StackTop,
    {Reset_Handler, NMI_Handler, HardFault_Handler, MemManage_Handler, BusFault_Handler,
     UsageFault_Handler, 0, 0, 0, 0, SVC_Handler, DebugMon_Handler, 0, PendSV_Handler, SysTick_Handler}};

static uint32_t *paint_top;       /* the stack pointer of the last board_stack_paint */
static uint32_t *deepest;         /* the deepest stack word found written since reset */
static uint32_t ticks_last;       /* the timer's elapsed ticks at the last reading */
static uint64_t ticks_high;       /* elapsed ticks of the timer's completed 2^32 periods */

/* Call the semihosting operation op with argument arg (the host's debugger interface). */
static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/* Give the current stack pointer. */
static uint32_t *stack_pointer(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

/* Paint every stack word from __StackLimit up to (not including) top. */
static void paint_below(uint32_t *top)
{
    uint32_t *p;
    for (p = &__StackLimit; p < top; p++) {
        *(volatile uint32_t *)p = STACK_PATTERN;
    }
}

/* Give the deepest stack word that no longer holds the pattern (__StackTop when none lost it). */
static uint32_t *first_written(void)
{
    uint32_t *p = &__StackLimit;
    while (p < &__StackTop && *(volatile uint32_t *)p == STACK_PATTERN) {
        p++;
    }
    return p;
}

/* From reset: FPU, .data, .bss, stack paint, semihosting streams, main, exit. */
void Reset_Handler(void)
{
    uint32_t *src = &__etext;
    uint32_t *dst;

    /* Full access to CP10 and CP11 (the FPU) before the first floating-point instruction. */
    SCB_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (dst = &__data_start__; dst < &__data_end__; dst++) {
        *dst = *src++;
    }
    for (dst = &__bss_start__; dst < &__bss_end__; dst++) {
        *dst = 0;
    }
    paint_top = stack_pointer();
    paint_below(paint_top);
    deepest = &__StackTop;
    __heap_limit = (uint32_t)(uintptr_t)&__HeapLimit;  /* malloc must not grow into the stack */
    initialise_monitor_handles();
    exit(main());
}

/* Any fault or unexpected exception: say so on the host and stop QEMU with status 1. */
void Fault_Handler(void)
{
    semihost(SEMIHOST_WRITE0, "board: fault or unexpected exception, stopping\n");
    semihost(SEMIHOST_EXIT, (const void *)(uintptr_t)ADP_STOPPED_RUNTIME_ERROR);
    for (;;) {
    }
}

/* newlib's exit calls the C++ destructor list through _fini; C has none. */
void _fini(void) {}

/* The matching constructor hook, for libraries that reference it; C has none. */
void _init(void) {}

/* Give the board's name. */
const char *board_name(void)
{
#if defined(__ARM_FP) && (__ARM_FP & 8)
    return "mps2-an500 (Cortex-M7, double-precision FPU)";
#else
    return "mps2-an386 (Cortex-M4F, single-precision FPU)";
#endif
}

/* Start timer 0 free-running from 2^32 - 1. */
void board_init(void)
{
    TIMER0[TIMER_CTRL] = 0;
    TIMER0[TIMER_RELOAD] = 0xFFFFFFFFu;
    TIMER0[TIMER_VALUE] = 0xFFFFFFFFu;
    TIMER0[TIMER_CTRL] = 1;   /* enable, no interrupt */
    ticks_last = 0;
    ticks_high = 0;
    if (board_init_hook) {
        board_init_hook();
    }
}

/* The MPS2 boards under QEMU with -icount count instructions. */
int board_counts_instructions(void) { return 1; }

/* Give the instructions since board_init: the timer's ticks (extended past 2^32) times 40. */
uint64_t board_instructions(void)
{
    uint32_t ticks = 0xFFFFFFFFu - TIMER0[TIMER_VALUE];
    if (ticks < ticks_last) {
        ticks_high += (uint64_t)1 << 32;   /* the counter wrapped since the last reading */
    }
    ticks_last = ticks;
    return (ticks_high + ticks) * INSTRUCTIONS_PER_TICK;
}

/* Note the deepest word written so far, then paint the free stack below this call. */
void board_stack_paint(void)
{
    uint32_t *written = first_written();
    if (written < deepest) {
        deepest = written;
    }
    paint_top = stack_pointer();
    paint_below(paint_top);
}

/* Give the bytes used below the last board_stack_paint's stack pointer since it painted. */
uint32_t board_stack_used(void)
{
    uint32_t *written = first_written();
    if (written < deepest) {
        deepest = written;
    }
    return written < paint_top ? (uint32_t)((uintptr_t)paint_top - (uintptr_t)written) : 0u;
}

/* Give the bytes between the top of the stack and the deepest word written since reset. */
uint32_t board_stack_high_water(void)
{
    uint32_t *written = first_written();
    if (written < deepest) {
        deepest = written;
    }
    return (uint32_t)((uintptr_t)&__StackTop - (uintptr_t)deepest);
}

/* Give the stack's size: __StackTop - __StackLimit. */
uint32_t board_stack_size(void)
{
    return (uint32_t)((uintptr_t)&__StackTop - (uintptr_t)&__StackLimit);
}
