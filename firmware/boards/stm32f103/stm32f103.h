/* The few STM32F103 registers the sync box uses (RM0008), by address. */
#ifndef SB_STM32F103_H
#define SB_STM32F103_H
#include <stdint.h>

#define REG32(a) (*(volatile uint32_t*)(a))

/* RCC, flash */
#define RCC_CR REG32(0x40021000u)
#define RCC_CFGR REG32(0x40021004u)
#define RCC_APB2ENR REG32(0x40021018u)
#define RCC_APB1ENR REG32(0x4002101Cu)
#define FLASH_ACR REG32(0x40022000u)
/* GPIO */
#define GPIOA_CRL REG32(0x40010800u)
#define GPIOC_CRH REG32(0x40011004u)
#define GPIOC_BSRR REG32(0x40011010u)
/* TIM2: 16-bit, four channels */
#define TIM2_CR1 REG32(0x40000000u)
#define TIM2_DIER REG32(0x4000000Cu)
#define TIM2_SR REG32(0x40000010u)
#define TIM2_EGR REG32(0x40000014u)
#define TIM2_CCMR1 REG32(0x40000018u)
#define TIM2_CCMR2 REG32(0x4000001Cu)
#define TIM2_CCER REG32(0x40000020u)
#define TIM2_CNT REG32(0x40000024u)
#define TIM2_PSC REG32(0x40000028u)
#define TIM2_ARR REG32(0x4000002Cu)
#define TIM2_CCR(n) REG32(0x40000034u + 4u * ((n) - 1u)) /* n = 1..4 */
/* USB full-speed device and its packet memory (256 half-words, each at a 32-bit address) */
#define USB_EPR(n) REG32(0x40005C00u + 4u * (n))
#define USB_CNTR REG32(0x40005C40u)
#define USB_ISTR REG32(0x40005C44u)
#define USB_DADDR REG32(0x40005C4Cu)
#define USB_BTABLE REG32(0x40005C50u)
#define USB_PMA(byte_offset) (*(volatile uint32_t*)(0x40006000u + 2u * (byte_offset)))
/* the chip's unique id (the box id) */
#define UID0 REG32(0x1FFFF7E8u)
#define UID1 REG32(0x1FFFF7ECu)
#define UID2 REG32(0x1FFFF7F0u)
/* NVIC */
#define NVIC_ISER0 REG32(0xE000E100u)
#define IRQ_TIM2 28

static inline void irq_off(void) { __asm volatile("cpsid i" ::: "memory"); }
static inline void irq_on(void) { __asm volatile("cpsie i" ::: "memory"); }
#endif
