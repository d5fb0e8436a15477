/* mps2.ld: the memory map of QEMU's mps2-an386 (Cortex-M4F) and mps2-an500 (Cortex-M7), the same
 * for both boards: code and constants in ZBT SSRAM1 at 0x00000000 (4 MB, where the vector table
 * must be at reset), data, heap and stack in ZBT SSRAM2/3 at 0x20000000 (4 MB). .data is loaded
 * after the code and copied to RAM by Reset_Handler (board/mps2.c), as from flash on a real board.
 * Part of a `hybridgen export`. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The stack: its top is the end of RAM; override with -Wl,--defsym=STACK_SIZE=... */
STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 0x20000;   /* 128 KB */

ENTRY(Reset_Handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        . = ALIGN(4);
    } > CODE

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > CODE

    .init_array :
    {
        __preinit_array_start = .; __preinit_array_end = .;
        __init_array_start = .; KEEP(*(.init_array*)) __init_array_end = .;
        __fini_array_start = .; KEEP(*(.fini_array*)) __fini_array_end = .;
    } > CODE

    . = ALIGN(4);
    __etext = .;

    .data : AT(__etext)
    {
        __data_start__ = .;
        *(.data*)
        . = ALIGN(4);
        __data_end__ = .;
    } > RAM

    .bss (NOLOAD) :
    {
        __bss_start__ = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(4);
        __bss_end__ = .;
    } > RAM

    /* The heap (newlib's malloc, for stdio's buffers) runs from `end` up to __HeapLimit. */
    end = .;
    __StackTop = ORIGIN(RAM) + LENGTH(RAM);
    __StackLimit = __StackTop - STACK_SIZE;
    __HeapLimit = __StackLimit;
    ASSERT(end <= __HeapLimit, "mps2.ld: .data and .bss leave no room for the stack")
}
