/* board.h: what the example closed loop (main.c) needs from the board it runs on.
 * Part of a `hybridgen export`; board/host.c implements it for a hosted C library, board/mps2.c for
 * QEMU's Arm MPS2 boards (mps2-an386: Cortex-M4F, mps2-an500: Cortex-M7). Port it to a real board by
 * writing these functions for its clock and stack. */
#ifndef BOARD_H
#define BOARD_H

#include <stdint.h>

/* Give the board's name, as the output's first line states it. */
const char *board_name(void);

/* Start what board_instructions and the stack figures need; called once, first thing in main. */
void board_init(void);

/* Give 1 when board_instructions counts instructions, 0 when it does not (the host). */
int board_counts_instructions(void);

/* Give the instructions executed since board_init (0 where not counted). */
uint64_t board_instructions(void);

/* Fill the free stack below the caller's frame with a known pattern (nothing where not measured). */
void board_stack_paint(void);

/* Give the bytes of stack used below the frame of the last board_stack_paint caller since that
 * call: the deepest word that no longer holds the pattern (0 where not measured). */
uint32_t board_stack_used(void);

/* Give the bytes of stack in use at the deepest point seen since reset (0 where not measured). */
uint32_t board_stack_high_water(void);

/* Give the size of the stack in bytes (0 where not known). */
uint32_t board_stack_size(void);

#endif /* BOARD_H */
