/* mcu_profile.c: a sampling profiler for an exported example on QEMU's MPS2 boards (bench/mcu.py).
 *
 * Linked into the example (make BOARD=... LDLIBS=mcu_profile.o), it starts SysTick from
 * board_init_hook: an interrupt every PROFILE_TICKS ticks of the 25 MHz core clock, which under
 * -icount shift=0 is every 40 * PROFILE_TICKS instructions. Each interrupt counts the interrupted
 * program counter in a histogram of PROFILE_BUCKET-byte buckets over the code; at exit every
 * non-zero bucket is printed as "# profile <address> <samples>", a comment line to the example's
 * output. bench/mcu.py maps the addresses to functions with arm-none-eabi-nm. The interrupt costs
 * instructions of its own: time a build without this file. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)   /* SysTick control and status */
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)   /* reload value */
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)   /* current value */
#define PROFILE_TICKS 251u         /* a prime: no loop of the program runs in step with the samples */
#define PROFILE_BUCKET 8u          /* bytes of code per histogram bucket */
#define PROFILE_CODE (512u * 1024u) /* the code the histogram covers, from address 0 */

void board_init_hook(void);
void SysTick_Handler(void);
void profile_sample(const uint32_t *frame);

static uint32_t histogram[PROFILE_CODE / PROFILE_BUCKET];
static uint32_t outside;  /* samples of a program counter past PROFILE_CODE */

/* Print every non-zero bucket at exit. */
static void profile_dump(void)
{
    uint32_t i;
    SYST_CSR = 0;
    for (i = 0; i < PROFILE_CODE / PROFILE_BUCKET; i++) {
        if (histogram[i]) {
            printf("# profile 0x%08lx %lu\n", (unsigned long)(i * PROFILE_BUCKET), (unsigned long)histogram[i]);
        }
    }
    printf("# profile outside %lu, every %lu instructions\n", (unsigned long)outside,
           (unsigned long)(40u * PROFILE_TICKS));
}

/* Start SysTick on the processor clock with its interrupt, and the dump at exit. */
void board_init_hook(void)
{
    atexit(profile_dump);
    SYST_RVR = PROFILE_TICKS - 1u;
    SYST_CVR = 0;
    SYST_CSR = 7u;   /* enable, interrupt, processor clock */
}

/* Count the program counter the exception frame holds (its seventh word). */
void profile_sample(const uint32_t *frame)
{
    uint32_t pc = frame[6];
    if (pc < PROFILE_CODE) {
        histogram[pc / PROFILE_BUCKET]++;
    } else {
        outside++;
    }
}

/* SysTick: hand the exception frame, at the stack pointer on entry, to profile_sample. */
__attribute__((naked)) void SysTick_Handler(void)
{
    __asm__ volatile("mov r0, sp\n\tb profile_sample");
}
