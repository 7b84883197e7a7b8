#include "sb_clock64.h"

static uint64_t mask_of(uint32_t bits) { return bits >= 32 ? 0xFFFFFFFFull : ((1ull << bits) - 1); }

void sb_clock64_init(sb_clock64* c, uint32_t bits) {
  c->bits = bits < 1 ? 1 : (bits > 32 ? 32 : bits);
  c->last = 0;
}

uint64_t sb_clock64_now(sb_clock64* c, uint32_t raw) {
  const uint64_t mask = mask_of(c->bits);
  uint64_t t = (c->last & ~mask) | ((uint64_t)raw & mask);
  if (t < c->last) t += mask + 1;  // the counter wrapped since the last reading
  c->last = t;
  return t;
}

uint64_t sb_clock64_before(const sb_clock64* c, uint32_t raw) {
  const uint64_t mask = mask_of(c->bits);
  uint64_t t = (c->last & ~mask) | ((uint64_t)raw & mask);
  if (t > c->last) t -= mask + 1;  // captured before the wrap that `last` is past
  return t;
}
