/* lm3s_sections.ld - the sections of an LM3S image (start-up: startup.c).
 * INCLUDEd by a memory map that defines the regions FLASH and RAM.
 *
 * Flash, from the start: the vector table (.vectors), the image identity
 * block (.tp_image_id, protocol/boot.json "image_id"), code, constants,
 * the .data image.
 *
 * RAM, from the bottom: .data, .bss, then the stack reserve at the top of
 * RAM (__stack_size bytes, __stack_bottom..__stack_top; the main loop and
 * the interrupt handlers share it).  What lies between _ebss and
 * __stack_bottom is unused: there is no heap, and the link fails if
 * malloc or _sbrk is pulled in.
 *
 * Symbols for the size report: __flash_start, __flash_length (the region
 * the application may use), _etext (end of code and constants), _sidata
 * (the .data image in flash), __flash_used (bytes of flash the image
 * takes), _sdata/_edata, _sbss/_ebss, __ram_start, __ram_length,
 * __stack_size, __stack_bottom, __stack_top.
 */
PROVIDE(__stack_size = 2048);

ENTRY(tp_lm3s_reset_handler)

SECTIONS
{
    .text : {
        __flash_start = .;
        KEEP(*(.vectors))
        /* the image identity block (imageid.c), at a fixed place after the
         * vectors so a host finds it at once (it may search for it too) */
        . = ALIGN(4);
        KEEP(*(.tp_image_id))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : {
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    } > FLASH
    _etext = .;

    .data : ALIGN(4) {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH
    _sidata = LOADADDR(.data);
    __flash_used = _sidata + SIZEOF(.data) - ORIGIN(FLASH);

    .bss (NOLOAD) : ALIGN(4) {
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    __ram_start = ORIGIN(RAM);
    __ram_length = LENGTH(RAM);
    __flash_length = LENGTH(FLASH);
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    __stack_bottom = __stack_top - __stack_size;

    /* sizes a board records for the size report (not loaded) */
    .tp_sizes 0 (INFO) : { KEEP(*(.tp_sizes)) }

    /DISCARD/ : { *(.ARM.attributes) *(.comment) *(.note*) }
}

ASSERT(__stack_bottom >= _ebss, "tripatrol: .data + .bss + the stack reserve exceed RAM")
ASSERT((__stack_size & 7) == 0, "tripatrol: __stack_size must be a multiple of 8")
ASSERT(!DEFINED(malloc) && !DEFINED(_malloc_r) && !DEFINED(_sbrk) && !DEFINED(_sbrk_r),
       "tripatrol: the heap (malloc/_sbrk) was linked in; the firmware must not allocate")
