/* Cortex-M3 start for the STM32F103: the vector table (the core's 16 entries and the 43 of the
 * chip; TIM2 at IRQ 28), .data copied from flash, .bss zeroed, main. */
#include <stdint.h>

extern uint32_t __stack_top, __data_load, __data_start, __data_end, __bss_start, __bss_end;
int main(void);
void TIM2_IRQHandler(void);

void Reset_Handler(void) {
  const uint32_t* from = &__data_load;
  for (uint32_t* to = &__data_start; to < &__data_end;) *to++ = *from++;
  for (uint32_t* z = &__bss_start; z < &__bss_end;) *z++ = 0;
  main();
  for (;;) {
  }
}

static void Default_Handler(void) {
  for (;;) {
  }
}

/* As addresses: the first entry is the stack's top, the rest are handlers. */
#define V(f) ((uintptr_t)(f))
__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[16 + 43] = {
    (uintptr_t)&__stack_top,
    V(Reset_Handler),
    V(Default_Handler), /* NMI */
    V(Default_Handler), /* HardFault */
    V(Default_Handler), /* MemManage */
    V(Default_Handler), /* BusFault */
    V(Default_Handler), /* UsageFault */
    0, 0, 0, 0,
    V(Default_Handler), /* SVC */
    V(Default_Handler), /* DebugMon */
    0,
    V(Default_Handler), /* PendSV */
    V(Default_Handler), /* SysTick */
    [16 + 28] = V(TIM2_IRQHandler),
};
