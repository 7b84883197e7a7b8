/* Edges from the capture interrupts to the main loop: a single-producer single-consumer ring.
 * A full ring drops the new edge and counts it; the channel's counter still counts it, so the
 * host sees the loss twice over (the drop count and a counter gap). */
#ifndef SB_EDGE_QUEUE_H
#define SB_EDGE_QUEUE_H
#include <stdint.h>

#include "../protocol/syncbox_protocol.h"

#define SB_EDGE_QUEUE_SIZE 256 /* a power of two */
#define SB_MAX_CHANNELS 8      /* inputs and outputs each */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  sb_edge ring[SB_EDGE_QUEUE_SIZE];
  volatile uint32_t head, tail; /* head: next to write (interrupt), tail: next to read (main) */
  uint32_t dropped;
  uint32_t input_counter[SB_MAX_CHANNELS], output_counter[SB_MAX_CHANNELS];
} sb_edge_queue;

void sb_edge_queue_init(sb_edge_queue* q);
/* From an interrupt: an edge on `channel` (an input number, or SB_OUTPUT_CHANNEL(k)). Returns
 * the channel's counter for it. */
uint32_t sb_edge_queue_push(sb_edge_queue* q, uint8_t channel, uint8_t flags, uint64_t t_ticks);
uint32_t sb_edge_queue_count(const sb_edge_queue* q);
/* Up to `max` of the oldest edges out; returns how many. */
uint32_t sb_edge_queue_pop(sb_edge_queue* q, sb_edge* out, uint32_t max);
#ifdef __cplusplus
}
#endif
#endif
