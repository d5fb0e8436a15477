/* host.c: board.h for a hosted C library (Linux, macOS, ...): no instruction counter, no stack
 * measurement, so the example prints '-' in those columns. Part of a `hybridgen export`. */
#include "board.h"

/* Give the board's name. */
const char *board_name(void) { return "host"; }

/* Nothing to start on the host. */
void board_init(void) {}

/* The host counts no instructions. */
int board_counts_instructions(void) { return 0; }

/* No instruction counter on the host: always 0. */
uint64_t board_instructions(void) { return 0; }

/* The host's stack is not measured: nothing to paint. */
void board_stack_paint(void) {}

/* Not measured on the host: 0. */
uint32_t board_stack_used(void) { return 0; }

/* Not measured on the host: 0. */
uint32_t board_stack_high_water(void) { return 0; }

/* Not known on the host: 0. */
uint32_t board_stack_size(void) { return 0; }
