#include "sb_led_code.h"

#define SB_LED_SEED 0x0001u

uint16_t sb_led_code_step(uint16_t state) {
  const uint16_t bit = (uint16_t)(((state >> 14) ^ (state >> 13)) & 1u);  // taps 15 and 14
  return (uint16_t)(((state << 1) | bit) & 0x7FFFu);
}

uint16_t sb_led_code_state(uint32_t index) {
  uint16_t s = SB_LED_SEED;
  for (uint32_t i = index % SB_LED_CODE_PERIOD; i > 0; --i) s = sb_led_code_step(s);
  return s;
}

int sb_led_code_bit(uint32_t index) { return sb_led_code_state(index) & 1u; }
