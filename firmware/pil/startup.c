/*
 * msvctl PIL firmware -- reset and fault handling for QEMU's mps2-an386 (Cortex-M4 with
 * FPU). The vector table sits at address 0 (section .isr_vector, mps2_an386.ld); the
 * reset handler enables the FPU (CPACR), copies .data, zeroes .bss and calls main().
 * A fault prints its status registers and the stacked PC through semihosting and ends
 * QEMU with exit code 3, so the host sees a crash instead of a hang.
 */
#include <stdint.h>

#include "semihost.h"

extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end, __stack_top;
int main(void);

void Reset_Handler(void) __attribute__((noreturn));
void Fault_Handler(void) __attribute__((naked));
void fault_report(const uint32_t *frame) __attribute__((noreturn, used));
void Default_Handler(void) __attribute__((noreturn));

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SCB_CFSR (*(volatile uint32_t *)0xE000ED28u)
#define SCB_HFSR (*(volatile uint32_t *)0xE000ED2Cu)
#define SCB_MMFAR (*(volatile uint32_t *)0xE000ED34u)
#define SCB_BFAR (*(volatile uint32_t *)0xE000ED38u)
#define SCB_SHCSR (*(volatile uint32_t *)0xE000ED24u)

typedef void (*vector)(void);

/* initial stack pointer, then the 15 system exceptions (no peripheral interrupt is used) */
__attribute__((section(".isr_vector"), used)) const vector msv_pil_vectors[16] = {
    (vector)(uintptr_t)&__stack_top,
    Reset_Handler,
    Default_Handler, /* NMI */
    Fault_Handler,   /* HardFault */
    Fault_Handler,   /* MemManage */
    Fault_Handler,   /* BusFault */
    Fault_Handler,   /* UsageFault */
    0, 0, 0, 0,
    Default_Handler, /* SVCall */
    Default_Handler, /* DebugMonitor */
    0,
    Default_Handler, /* PendSV */
    Default_Handler, /* SysTick (its interrupt is never enabled) */
};

void Reset_Handler(void)
{
    const uint32_t *src;
    uint32_t *dst;
    /* full access to CP10 and CP11 (the FPU) before any floating-point instruction */
    SCB_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    /* MemManage, BusFault and UsageFault as their own exceptions (clearer reports) */
    SCB_SHCSR |= (1u << 16) | (1u << 17) | (1u << 18);
    for (src = &__data_load, dst = &__data_start; dst < &__data_end;) {
        *dst++ = *src++;
    }
    for (dst = &__bss_start; dst < &__bss_end;) {
        *dst++ = 0u;
    }
    sh_exit((uint32_t)main());
}

static void put_hex(char *p, uint32_t v)
{
    int i;
    for (i = 7; i >= 0; --i) {
        const uint32_t d = v & 0xFu;
        p[i] = (char)(d < 10u ? '0' + (int)d : 'a' + (int)d - 10);
        v >>= 4;
    }
}

void fault_report(const uint32_t *frame)
{
    /* "msvctl-pil: fault CFSR=........ HFSR=........ PC=........ LR=........ ADDR=........\n" */
    static char msg[] = "msvctl-pil: fault CFSR=........ HFSR=........ PC=........ "
                        "LR=........ ADDR=........\n";
    const uint32_t cfsr = SCB_CFSR;
    put_hex(msg + 23, cfsr);
    put_hex(msg + 37, SCB_HFSR);
    put_hex(msg + 49, frame[6]);
    put_hex(msg + 61, frame[5]);
    put_hex(msg + 75, (cfsr & 0x8000u) ? SCB_BFAR : ((cfsr & 0x80u) ? SCB_MMFAR : 0u));
    sh_write0(msg);
    sh_exit(3u);
}

/* the exception frame is on the stack the faulting code used (MSP or PSP, bit 2 of LR) */
void Fault_Handler(void)
{
    __asm__ volatile("tst lr, #4\n\t"
                     "ite eq\n\t"
                     "mrseq r0, msp\n\t"
                     "mrsne r0, psp\n\t"
                     "b fault_report\n");
}

void Default_Handler(void)
{
    sh_write0("msvctl-pil: unexpected exception\n");
    sh_exit(3u);
}
