/*
 * msvctl PIL firmware -- memory map of QEMU's mps2-an386 (ARM AN386: Cortex-M4 with FPU):
 * 4 MB ZBT SSRAM1 at 0x00000000 holds code and constants (the "flash"; QEMU loads the
 * ELF there and the core boots from the vector table at 0), 4 MB ZBT SSRAM2/3 at
 * 0x20000000 holds data, bss and the stack (STACK_SIZE at the top, painted by the PIL
 * loop to measure the worst stack of each call). No heap: nothing here provides one.
 */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 16K;

ENTRY(Reset_Handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.isr_vector))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx :
    {
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    } > FLASH

    .data : ALIGN(4)
    {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        __bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    __stack_limit = __stack_top - STACK_SIZE;
    ASSERT(__bss_end <= __stack_limit, "msvctl-pil: data and bss overlap the stack")
}
