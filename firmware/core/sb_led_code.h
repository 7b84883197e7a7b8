/* The LED frame code: the LED in view of a camera shows one bit per trigger pulse of a
 * maximal-length sequence (LFSR x^15 + x^14 + 1, period 32767), so any 15 consecutive frames of
 * video tell which pulse each frame was exposed at: the video's own timing can be checked
 * against the box's edges. */
#ifndef SB_LED_CODE_H
#define SB_LED_CODE_H
#include <stdint.h>

#define SB_LED_CODE_BITS 15
#define SB_LED_CODE_PERIOD 32767u

#ifdef __cplusplus
extern "C" {
#endif

/* The bit shown at pulse `index` (0 = the first pulse after start). */
int sb_led_code_bit(uint32_t index);
/* The state after `index` steps; step with sb_led_code_step for the bits in order. */
uint16_t sb_led_code_state(uint32_t index);
uint16_t sb_led_code_step(uint16_t state);
/* The bit a state shows. */
static inline int sb_led_code_bit_of_state(uint16_t state) { return state & 1u; }
#ifdef __cplusplus
}
#endif
#endif
