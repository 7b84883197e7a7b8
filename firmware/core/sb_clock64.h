/* A free-running hardware counter (16 or 32 bits) extended to 64 bits across its wraps. */
#ifndef SB_CLOCK64_H
#define SB_CLOCK64_H
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint32_t bits;     /* width of the hardware counter, 1..32 */
  uint64_t last;     /* the last extended reading [ticks] */
} sb_clock64;

void sb_clock64_init(sb_clock64* c, uint32_t bits);
/* The counter read now: must be called at least once per wrap (the overflow interrupt does). */
uint64_t sb_clock64_now(sb_clock64* c, uint32_t raw);
/* A value the counter had at most one wrap before the last sb_clock64_now (an input capture
 * register read in its interrupt after reading the counter). */
uint64_t sb_clock64_before(const sb_clock64* c, uint32_t raw);
#ifdef __cplusplus
}
#endif
#endif
