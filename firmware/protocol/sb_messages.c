/* Payloads of the sync box protocol, packed field by field (little-endian, no struct layout
 * assumed: the host and the box may pad differently). */
#include "syncbox_protocol.h"

static uint8_t* put8(uint8_t* p, uint8_t v) { *p++ = v; return p; }
static uint8_t* put16(uint8_t* p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); return p + 2; }
static uint8_t* put32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
  return p + 4;
}
static uint8_t* put64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = (uint8_t)(v >> (8 * i));
  return p + 8;
}
static const uint8_t* get8(const uint8_t* p, uint8_t* v) { *v = *p; return p + 1; }
static const uint8_t* get16(const uint8_t* p, uint16_t* v) { *v = (uint16_t)(p[0] | (p[1] << 8)); return p + 2; }
static const uint8_t* get32(const uint8_t* p, uint32_t* v) {
  *v = 0;
  for (int i = 0; i < 4; ++i) *v |= (uint32_t)p[i] << (8 * i);
  return p + 4;
}
static const uint8_t* get64(const uint8_t* p, uint64_t* v) {
  *v = 0;
  for (int i = 0; i < 8; ++i) *v |= (uint64_t)p[i] << (8 * i);
  return p + 8;
}

size_t sb_pack_hello_reply(const sb_hello_reply* m, uint8_t* out) {
  uint8_t* p = put8(put8(put8(put8(out, m->protocol_version), m->n_inputs), m->n_outputs), m->flags);
  p = put32(put32(put32(p, m->timer_hz), m->firmware_version), m->box_id);
  return (size_t)(p - out);
}
int sb_unpack_hello_reply(const uint8_t* in, size_t n, sb_hello_reply* m) {
  if (n != SB_HELLO_REPLY_BYTES) return SB_ERR_PAYLOAD;
  const uint8_t* p = get8(get8(get8(get8(in, &m->protocol_version), &m->n_inputs), &m->n_outputs), &m->flags);
  get32(get32(get32(p, &m->timer_hz), &m->firmware_version), &m->box_id);
  return SB_OK;
}

size_t sb_pack_output_config(const sb_output_config* m, uint8_t* out) {
  uint8_t* p = put8(put8(put8(put8(out, m->output), m->mode), m->input), m->reserved);
  p = put16(put16(p, m->mul), m->div);
  p = put32(put32(put32(p, (uint32_t)m->phase_ticks), m->pulse_ticks), m->period_ticks);
  return (size_t)(p - out);
}
int sb_unpack_output_config(const uint8_t* in, size_t n, sb_output_config* m) {
  if (n != SB_OUTPUT_CONFIG_BYTES) return SB_ERR_PAYLOAD;
  const uint8_t* p = get8(get8(get8(get8(in, &m->output), &m->mode), &m->input), &m->reserved);
  p = get16(get16(p, &m->mul), &m->div);
  uint32_t phase;
  get32(get32(get32(p, &phase), &m->pulse_ticks), &m->period_ticks);
  m->phase_ticks = (int32_t)phase;
  return SB_OK;
}

size_t sb_pack_led_config(const sb_led_config* m, uint8_t* out) { return (size_t)(put8(put8(out, m->enable), m->output) - out); }
int sb_unpack_led_config(const uint8_t* in, size_t n, sb_led_config* m) {
  if (n != SB_LED_CONFIG_BYTES) return SB_ERR_PAYLOAD;
  get8(get8(in, &m->enable), &m->output);
  return SB_OK;
}

size_t sb_pack_ping(const sb_ping* m, uint8_t* out) { return (size_t)(put32(out, m->ping_id) - out); }
int sb_unpack_ping(const uint8_t* in, size_t n, sb_ping* m) {
  if (n != SB_PING_BYTES) return SB_ERR_PAYLOAD;
  get32(in, &m->ping_id);
  return SB_OK;
}

size_t sb_pack_pong(const sb_pong* m, uint8_t* out) {
  return (size_t)(put64(put64(put32(out, m->ping_id), m->rx_ticks), m->tx_ticks) - out);
}
int sb_unpack_pong(const uint8_t* in, size_t n, sb_pong* m) {
  if (n != SB_PONG_BYTES) return SB_ERR_PAYLOAD;
  get64(get64(get32(in, &m->ping_id), &m->rx_ticks), &m->tx_ticks);
  return SB_OK;
}

size_t sb_pack_ack(const sb_ack* m, uint8_t* out) { return (size_t)(put8(put8(out, m->type), m->code) - out); }
int sb_unpack_ack(const uint8_t* in, size_t n, sb_ack* m) {
  if (n != SB_ACK_BYTES) return SB_ERR_PAYLOAD;
  get8(get8(in, &m->type), &m->code);
  return SB_OK;
}

size_t sb_pack_error(const sb_error* m, uint8_t* out) {
  return (size_t)(put16(put8(put8(out, m->code), m->about_type), m->about_seq) - out);
}
int sb_unpack_error(const uint8_t* in, size_t n, sb_error* m) {
  if (n != SB_ERROR_BYTES) return SB_ERR_PAYLOAD;
  get16(get8(get8(in, &m->code), &m->about_type), &m->about_seq);
  return SB_OK;
}

size_t sb_pack_status(const sb_status* m, uint8_t* out) {
  uint8_t* p = put32(put32(put32(out, m->rx_frames), m->rx_bad_crc), m->rx_too_long);
  p = put32(put32(put32(p, m->rx_bad_framing), m->rx_unknown), m->rx_seq_gaps);
  p = put32(put32(p, m->edges_dropped), m->triggers_missed);
  p = put32(put8(put8(p, m->running), m->locked), (uint32_t)m->phase_error_ticks);
  return (size_t)(p - out);
}
int sb_unpack_status(const uint8_t* in, size_t n, sb_status* m) {
  if (n != SB_STATUS_BYTES) return SB_ERR_PAYLOAD;
  const uint8_t* p = get32(get32(get32(in, &m->rx_frames), &m->rx_bad_crc), &m->rx_too_long);
  p = get32(get32(get32(p, &m->rx_bad_framing), &m->rx_unknown), &m->rx_seq_gaps);
  p = get32(get32(p, &m->edges_dropped), &m->triggers_missed);
  uint32_t phase;
  get32(get8(get8(p, &m->running), &m->locked), &phase);
  m->phase_error_ticks = (int32_t)phase;
  return SB_OK;
}

size_t sb_pack_edges(const sb_edges_header* h, const sb_edge* edges, uint8_t* out) {
  uint8_t* p = put8(put32(out, h->dropped_total), h->count);
  for (uint8_t i = 0; i < h->count; ++i) p = put64(put32(put8(put8(p, edges[i].channel), edges[i].flags), edges[i].counter), edges[i].t_ticks);
  return (size_t)(p - out);
}
int sb_unpack_edges(const uint8_t* in, size_t n, sb_edges_header* h, sb_edge* edges) {
  if (n < SB_EDGES_HEADER_BYTES) return SB_ERR_PAYLOAD;
  const uint8_t* p = get8(get32(in, &h->dropped_total), &h->count);
  if (h->count > SB_MAX_EDGES_PER_FRAME || n != SB_EDGES_HEADER_BYTES + (size_t)h->count * SB_EDGE_BYTES) return SB_ERR_PAYLOAD;
  for (uint8_t i = 0; i < h->count; ++i) p = get64(get32(get8(get8(p, &edges[i].channel), &edges[i].flags), &edges[i].counter), &edges[i].t_ticks);
  return SB_OK;
}
