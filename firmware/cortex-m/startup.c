/* startup.c -- reset and vector table for an ARMv7E-M (Cortex-M4F) part; the board's IRQs are in
   board.c. Copies .data, zeroes .bss, enables the FPU (the build uses the hard-float ABI), calls main. */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(void);
void Reset_Handler(void);
void SysTick_Handler(void);
void USART2_IRQHandler(void);

static void Default_Handler(void)
{
    for (;;) {
    }
}

#define CPACR (*(volatile uint32_t *)0xE000ED88u)

void Reset_Handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    CPACR |= 0xFu << 20;                       /* CP10, CP11 full access: the FPU */
    while (dst < &_edata)
        *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss; dst++)
        *dst = 0;
    main();
    for (;;) {
    }
}

/* 16 core vectors, then the STM32F407's 82 IRQs (USART2 is IRQ 38) */
__attribute__((section(".isr_vector"), used))
void (*const vectors[16 + 82])(void) = {
    (void (*)(void))(uintptr_t)&_estack, Reset_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, 0, 0, 0, 0, Default_Handler,
    Default_Handler, 0, Default_Handler, SysTick_Handler,
    [16 + 38] = USART2_IRQHandler,
};
