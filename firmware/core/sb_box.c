#include "sb_box.h"

#include <string.h>

#include "sb_led_code.h"

void sb_box_init(sb_box* box, const sb_hal* hal, const sb_hello_reply* identity) {
  memset(box, 0, sizeof *box);
  box->identity = *identity;
  box->identity.protocol_version = SB_PROTOCOL_VERSION;
  if (box->identity.n_inputs > SB_MAX_CHANNELS) box->identity.n_inputs = SB_MAX_CHANNELS;
  if (box->identity.n_outputs > SB_MAX_OUTPUTS) box->identity.n_outputs = SB_MAX_OUTPUTS;
  box->hal = hal;
  box->min_lead_ticks = identity->timer_hz / 10000u + 1;  // 100 us
  box->flush_ticks = identity->timer_hz / 200u;            // 5 ms
  sb_edge_queue_init(&box->edges);
  sb_reader_init(&box->reader);
}

/* ---- triggers ---------------------------------------------------------------------------- */

static void set_next_pulse(sb_box* box, uint8_t k, uint64_t now) {
  uint64_t due;
  if (!box->running || !sb_trigger_next(&box->outputs[k], now + box->min_lead_ticks, &due, &box->status.triggers_missed)) return;
  if (box->scheduled[k] && box->scheduled_due[k] == due) return;
  box->scheduled[k] = 1;
  box->scheduled_due[k] = due;
  box->hal->schedule(box->hal->ctx, k, due, box->outputs[k].config.pulse_ticks);
}

void sb_box_on_input_edge(sb_box* box, uint8_t input, int rising, uint64_t t) {
  if (!box->running || input >= box->identity.n_inputs) return;
  const uint32_t counter = sb_edge_queue_push(&box->edges, input, rising ? SB_EDGE_RISING : 0, t);
  if (!rising) return;
  for (uint8_t k = 0; k < box->identity.n_outputs; ++k) {
    sb_trigger* out = &box->outputs[k];
    if (out->config.mode != SB_OUTPUT_FOLLOW || out->config.input != input) continue;
    const int was_locked = sb_trigger_locked(out);
    sb_trigger_on_input(out, counter, t);
    if (k == 0) box->status.phase_error_ticks = out->last_error_ticks;
    if (was_locked && !sb_trigger_locked(out) && box->scheduled[k]) {  // the input changed: stop until locked again
      box->hal->cancel(box->hal->ctx, k);
      box->scheduled[k] = 0;
    }
    uint64_t due;
    if (!box->scheduled[k]) set_next_pulse(box, k, t);
    else if (sb_trigger_due(out, &due) && due >= t + box->min_lead_ticks && due != box->scheduled_due[k]) {
      box->scheduled_due[k] = due;  // the loop moved: the pulse set moves with it (one about to fire stays)
      box->hal->schedule(box->hal->ctx, k, due, out->config.pulse_ticks);
    }
  }
}

void sb_box_on_fired(sb_box* box, uint8_t output, uint64_t t) {
  if (output >= box->identity.n_outputs) return;
  sb_edge_queue_push(&box->edges, SB_OUTPUT_CHANNEL(output), SB_EDGE_RISING, t);
  if (box->led.enable && box->led.output == output) {
    box->hal->led(box->hal->ctx, sb_led_code_bit_of_state(box->led_state));
    box->led_state = sb_led_code_step(box->led_state);
  }
  box->scheduled[output] = 0;
  sb_trigger_fired(&box->outputs[output]);
  set_next_pulse(box, output, t);
}

/* ---- replies ----------------------------------------------------------------------------- */

static void reply(sb_box* box, uint8_t type, const uint8_t* payload, uint8_t n) {
  uint8_t frame[SB_MAX_FRAME];
  const size_t size = sb_frame_write(type, box->tx_seq, payload, n, frame);
  if (box->replies_used + size > sizeof box->replies) return;  // the host is not reading: it will see the seq gap
  ++box->tx_seq;
  memcpy(box->replies + box->replies_used, frame, size);
  box->replies_used += size;
}

static void ack(sb_box* box, uint8_t type, uint8_t code) {
  const sb_ack a = {type, code};
  uint8_t p[SB_ACK_BYTES];
  reply(box, SB_ACK, p, (uint8_t)sb_pack_ack(&a, p));
}

static void error_reply(sb_box* box, uint8_t code, uint8_t about_type, uint16_t about_seq) {
  const sb_error e = {code, about_type, about_seq};
  uint8_t p[SB_ERROR_BYTES];
  reply(box, SB_ERROR, p, (uint8_t)sb_pack_error(&e, p));
}

static void status_reply(sb_box* box) {
  box->status.edges_dropped = box->edges.dropped;
  box->status.running = (uint8_t)box->running;
  box->status.locked = 0;
  for (uint8_t k = 0; k < box->identity.n_outputs; ++k)
    if (box->outputs[k].config.mode == SB_OUTPUT_FOLLOW && sb_trigger_locked(&box->outputs[k])) box->status.locked |= (uint8_t)(1u << k);
  uint8_t p[SB_STATUS_BYTES];
  reply(box, SB_STATUS, p, (uint8_t)sb_pack_status(&box->status, p));
}

/* ---- requests ---------------------------------------------------------------------------- */

static uint8_t configure(sb_box* box, const sb_packet* in) {
  sb_output_config c;
  if (sb_unpack_output_config(in->payload, in->length, &c) != SB_OK) return SB_ERR_PAYLOAD;
  if (box->running) return SB_ERR_STATE;
  if (c.output >= box->identity.n_outputs || c.mode > SB_OUTPUT_FREE) return SB_ERR_ARGUMENT;
  if (c.mode == SB_OUTPUT_FOLLOW && (c.input >= box->identity.n_inputs || c.mul == 0 || c.div == 0)) return SB_ERR_ARGUMENT;
  if (c.mode == SB_OUTPUT_FREE && c.period_ticks <= c.pulse_ticks) return SB_ERR_ARGUMENT;
  sb_trigger_init(&box->outputs[c.output], &c);
  return SB_OK;
}

static uint8_t start(sb_box* box, uint64_t now) {
  if (box->running) return SB_ERR_STATE;
  sb_edge_queue_init(&box->edges);  // counters count from the start
  box->led_state = sb_led_code_state(0);
  box->running = 1;
  for (uint8_t k = 0; k < box->identity.n_outputs; ++k) {
    const sb_output_config config = box->outputs[k].config;  // the loop starts afresh, its settings kept
    sb_trigger_init(&box->outputs[k], &config);
    sb_trigger_start(&box->outputs[k], now + box->min_lead_ticks);
    box->scheduled[k] = 0;
    set_next_pulse(box, k, now);
  }
  return SB_OK;
}

static uint8_t stop(sb_box* box) {
  box->running = 0;
  for (uint8_t k = 0; k < box->identity.n_outputs; ++k)
    if (box->scheduled[k]) {
      box->hal->cancel(box->hal->ctx, k);
      box->scheduled[k] = 0;
    }
  return SB_OK;
}

static uint8_t set_led(sb_box* box, const sb_packet* in) {
  sb_led_config c;
  if (sb_unpack_led_config(in->payload, in->length, &c) != SB_OK) return SB_ERR_PAYLOAD;
  if (c.output >= box->identity.n_outputs) return SB_ERR_ARGUMENT;
  box->led = c;
  if (!c.enable) box->hal->led(box->hal->ctx, 0);
  return SB_OK;
}

static uint8_t ping(sb_box* box, const sb_packet* in, uint64_t now) {
  sb_ping p;
  if (sb_unpack_ping(in->payload, in->length, &p) != SB_OK) return SB_ERR_PAYLOAD;
  box->pong.ping_id = p.ping_id;
  box->pong.rx_ticks = now;
  box->pong_pending = 1;  // its tx time is taken when it leaves (sb_box_poll)
  return SB_OK;
}

static void handle(sb_box* box, const sb_packet* in, uint64_t now) {
  if (box->rx_seq_known && in->seq != box->rx_seq_next) ++box->status.rx_seq_gaps;
  box->rx_seq_known = 1;
  box->rx_seq_next = (uint16_t)(in->seq + 1);
  ++box->status.rx_frames;
  const int empty = in->length == 0;
  uint8_t p[SB_HELLO_REPLY_BYTES];
  switch (in->type) {
    case SB_HELLO:
      if (empty) reply(box, SB_HELLO_REPLY, p, (uint8_t)sb_pack_hello_reply(&box->identity, p));
      else ack(box, in->type, SB_ERR_PAYLOAD);
      break;
    case SB_CONFIGURE: ack(box, in->type, configure(box, in)); break;
    case SB_START: ack(box, in->type, empty ? start(box, now) : SB_ERR_PAYLOAD); break;
    case SB_STOP: ack(box, in->type, empty ? stop(box) : SB_ERR_PAYLOAD); break;
    case SB_GET_STATUS:
      if (empty) status_reply(box);
      else ack(box, in->type, SB_ERR_PAYLOAD);
      break;
    case SB_SET_LED: ack(box, in->type, set_led(box, in)); break;
    case SB_PING: {  // answered by a PONG, or an ACK saying why not
      const uint8_t code = ping(box, in, now);
      if (code != SB_OK) ack(box, in->type, code);
      break;
    }
    default:
      ++box->status.rx_unknown;
      error_reply(box, SB_ERR_TYPE, in->type, in->seq);
  }
}

void sb_box_rx(sb_box* box, const uint8_t* bytes, size_t n, uint64_t now) {
  const uint8_t* at = bytes;
  const uint8_t* end = bytes + n;
  sb_packet packet;
  for (;;) {
    const int r = sb_reader_feed(&box->reader, &at, end, &packet);
    if (r < 0) return;
    if (r == SB_OK) {
      handle(box, &packet, now);
      continue;
    }
    if (r == SB_ERR_CRC) ++box->status.rx_bad_crc;
    else if (r == SB_ERR_TOO_LONG) ++box->status.rx_too_long;
    else ++box->status.rx_bad_framing;
    error_reply(box, (uint8_t)r, 0, 0);
  }
}

/* ---- to the host ------------------------------------------------------------------------- */

static size_t take_replies(sb_box* box, uint8_t* out, size_t cap) {
  // whole frames only: up to the last delimiter that fits
  size_t n = box->replies_used < cap ? box->replies_used : cap;
  while (n > 0 && box->replies[n - 1] != 0) --n;
  memcpy(out, box->replies, n);
  memmove(box->replies, box->replies + n, box->replies_used - n);
  box->replies_used -= n;
  return n;
}

size_t sb_box_poll(sb_box* box, uint64_t now, uint8_t* out, size_t cap) {
  size_t used = take_replies(box, out, cap);
  uint8_t payload[SB_MAX_PAYLOAD];
  if (box->pong_pending && cap - used >= SB_MAX_FRAME) {
    box->pong.tx_ticks = now;
    const size_t n = sb_frame_write(SB_PONG, box->tx_seq++, payload, (uint8_t)sb_pack_pong(&box->pong, payload), out + used);
    used += n;
    box->pong_pending = 0;
  }
  while (cap - used >= SB_MAX_FRAME) {
    const uint32_t waiting = sb_edge_queue_count(&box->edges);
    if (waiting == 0) break;
    const uint64_t oldest = box->edges.ring[box->edges.tail & (SB_EDGE_QUEUE_SIZE - 1)].t_ticks;
    if (waiting < SB_MAX_EDGES_PER_FRAME && now < oldest + box->flush_ticks) break;
    sb_edge edges[SB_MAX_EDGES_PER_FRAME];
    sb_edges_header h;
    h.count = (uint8_t)sb_edge_queue_pop(&box->edges, edges, SB_MAX_EDGES_PER_FRAME);
    h.dropped_total = box->edges.dropped;
    used += sb_frame_write(SB_EDGES, box->tx_seq++, payload, (uint8_t)sb_pack_edges(&h, edges, payload), out + used);
  }
  return used;
}
