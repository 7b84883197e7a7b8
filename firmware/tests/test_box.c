/* The box as the host sees it: hello, configure, start, ping; bad requests; edge bursts faster
 * than the link drains them; the LED code on a trigger output. */
#include <string.h>

#include "../core/sb_led_code.h"
#include "fake_hal.h"
#include "sb_test.h"

typedef struct {
  int hello, acks, pongs, errors, status, edge_frames;
  sb_hello_reply hello_reply;
  sb_ack last_ack;
  sb_pong last_pong;
  sb_error last_error;
  sb_status last_status;
  uint32_t edges, dropped_total, last_counter[2];
  int seen[2], counters_in_order;
  uint16_t next_seq;
  int seq_gaps;
} inbox;

static void collect(void* ctx, const sb_packet* p) {
  inbox* in = ctx;
  if (p->seq != in->next_seq) ++in->seq_gaps;
  in->next_seq = (uint16_t)(p->seq + 1);
  switch (p->type) {
    case SB_HELLO_REPLY: in->hello += sb_unpack_hello_reply(p->payload, p->length, &in->hello_reply) == SB_OK; break;
    case SB_ACK: in->acks += sb_unpack_ack(p->payload, p->length, &in->last_ack) == SB_OK; break;
    case SB_PONG: in->pongs += sb_unpack_pong(p->payload, p->length, &in->last_pong) == SB_OK; break;
    case SB_ERROR: in->errors += sb_unpack_error(p->payload, p->length, &in->last_error) == SB_OK; break;
    case SB_STATUS: in->status += sb_unpack_status(p->payload, p->length, &in->last_status) == SB_OK; break;
    case SB_EDGES: {
      sb_edges_header h;
      sb_edge e[SB_MAX_EDGES_PER_FRAME];
      CHECK_EQ(sb_unpack_edges(p->payload, p->length, &h, e), SB_OK);
      ++in->edge_frames;
      in->edges += h.count;
      in->dropped_total = h.dropped_total;
      for (int i = 0; i < h.count; ++i) {
        const int ch = e[i].channel & 1;
        in->counters_in_order &= !in->seen[ch] || e[i].counter > in->last_counter[ch];
        in->seen[ch] = 1;
        in->last_counter[ch] = e[i].counter;
      }
      break;
    }
    default: CHECK(0);
  }
}

static sb_box box;
static fake_board board;
static sb_hal hal;
static fake_host host;

static void fresh_box(void) {
  hal = fake_hal(&board);
  const sb_hello_reply id = {0, 2, 2, 0, 1000000, 0x000100, 0xB0C5};
  sb_box_init(&box, &hal, &id);
  fake_host_init(&host);
}

static void hello_configure_start_ping(void) {
  fresh_box();
  inbox in;
  memset(&in, 0, sizeof in);
  fake_host_send(&host, &box, SB_HELLO, NULL, 0, 10);
  fake_host_read(&host, &box, 11, 4096, collect, &in);
  CHECK_EQ(in.hello, 1);
  CHECK_EQ(in.hello_reply.protocol_version, SB_PROTOCOL_VERSION);
  CHECK_EQ(in.hello_reply.box_id, 0xB0C5);
  CHECK_EQ(in.hello_reply.timer_hz, 1000000);

  uint8_t p[SB_MAX_PAYLOAD];
  sb_output_config c = {0, SB_OUTPUT_FREE, 0, 0, 0, 0, 0, 1000, 33333};
  fake_host_send(&host, &box, SB_CONFIGURE, p, (uint8_t)sb_pack_output_config(&c, p), 20);
  c.output = 7;  // no such output
  fake_host_send(&host, &box, SB_CONFIGURE, p, (uint8_t)sb_pack_output_config(&c, p), 20);
  fake_host_read(&host, &box, 21, 4096, collect, &in);
  CHECK_EQ(in.acks, 2);
  CHECK_EQ(in.last_ack.code, SB_ERR_ARGUMENT);

  const sb_led_config led = {1, 0};
  fake_host_send(&host, &box, SB_SET_LED, p, (uint8_t)sb_pack_led_config(&led, p), 30);
  fake_host_send(&host, &box, SB_START, NULL, 0, 1000);
  fake_host_read(&host, &box, 1001, 4096, collect, &in);
  CHECK_EQ(in.last_ack.type, SB_START);
  CHECK_EQ(in.last_ack.code, SB_OK);
  CHECK(board.set[0]);  // the free-running output set its first pulse
  c.output = 0;
  fake_host_send(&host, &box, SB_CONFIGURE, p, (uint8_t)sb_pack_output_config(&c, p), 1002);
  fake_host_read(&host, &box, 1003, 4096, collect, &in);
  CHECK_EQ(in.last_ack.code, SB_ERR_STATE);  // not while running

  // 30 frames of the free output: edges reported on its channel, the LED showing the code
  fake_fire_due(&board, &box, 1000 + 30 * 33333, NULL, NULL);
  CHECK_EQ(board.due[0], 1000 + box.min_lead_ticks + 30 * 33333ull);
  CHECK_EQ(board.led_writes, 30);
  int led_wrong = 0;
  for (uint32_t j = 0; j < 30; ++j) led_wrong += board.led_history[j] != sb_led_code_bit(j);
  CHECK_EQ(led_wrong, 0);
  fake_host_read(&host, &box, 2000000, 4096, collect, &in);
  CHECK_EQ(in.edges, 30);

  const sb_ping ping = {77};
  fake_host_send(&host, &box, SB_PING, p, (uint8_t)sb_pack_ping(&ping, p), 2000010);
  fake_host_read(&host, &box, 2000025, 4096, collect, &in);
  CHECK_EQ(in.pongs, 1);
  CHECK_EQ(in.last_pong.ping_id, 77);
  CHECK_EQ(in.last_pong.rx_ticks, 2000010);
  CHECK_EQ(in.last_pong.tx_ticks, 2000025);
  CHECK_EQ(in.seq_gaps, 0);

  fake_host_send(&host, &box, SB_STOP, NULL, 0, 2000100);
  CHECK(!board.set[0]);
  CHECK(board.cancels >= 1);
}

static void bad_requests(void) {
  fresh_box();
  inbox in;
  memset(&in, 0, sizeof in);
  uint8_t junk[1000];
  for (size_t i = 0; i < sizeof junk; ++i) junk[i] = (uint8_t)(i % 255 + 1);  // no zeros: one frame far too long
  sb_box_rx(&box, junk, sizeof junk, 1);
  const uint8_t zero = 0;
  sb_box_rx(&box, &zero, 1, 1);
  uint8_t frame[SB_MAX_FRAME];
  size_t n = sb_frame_write(SB_HELLO, 5, NULL, 0, frame);
  frame[1] ^= 0x02;  // a flipped bit (of a data byte: it stays non-zero)
  sb_box_rx(&box, frame, n, 2);
  fake_host_send(&host, &box, 0x55, NULL, 0, 3);  // a type the box does not know
  fake_host_send(&host, &box, SB_PING, junk, 3, 4);  // a ping of the wrong size
  host.seq += 4;                                      // frames lost on the way
  fake_host_send(&host, &box, SB_GET_STATUS, NULL, 0, 5);
  fake_host_read(&host, &box, 6, 4096, collect, &in);
  CHECK_EQ(in.status, 1);
  CHECK_EQ(in.last_status.rx_too_long, 1);
  CHECK_EQ(in.last_status.rx_bad_crc + in.last_status.rx_bad_framing, 1);
  CHECK_EQ(in.last_status.rx_unknown, 1);
  CHECK_EQ(in.last_status.rx_seq_gaps, 1);
  CHECK_EQ(in.last_status.rx_frames, 3);
  CHECK_EQ(in.errors, 3);
  CHECK_EQ(in.acks, 1);
  CHECK_EQ(in.last_ack.code, SB_ERR_PAYLOAD);
  // and the box still answers
  fake_host_send(&host, &box, SB_HELLO, NULL, 0, 7);
  fake_host_read(&host, &box, 8, 4096, collect, &in);
  CHECK_EQ(in.hello, 1);
}

static void bursts_beyond_the_link(void) {
  fresh_box();
  inbox in;
  memset(&in, 0, sizeof in);
  in.counters_in_order = 1;
  fake_host_send(&host, &box, SB_START, NULL, 0, 0);
  // 20000 edges at 100 kHz on two inputs, while the link takes one frame a millisecond (16 edges/ms)
  uint64_t t = 100;
  const uint32_t pushed = 20000;
  for (uint32_t i = 0; i < pushed; ++i, t += 10) {
    sb_box_on_input_edge(&box, (uint8_t)(i & 1), 1, t);
    if (i % 100 == 0) fake_host_read(&host, &box, t, SB_MAX_FRAME, collect, &in);
  }
  for (int i = 0; i < 100; ++i) fake_host_read(&host, &box, t + 10000 * (uint64_t)i, SB_MAX_FRAME, collect, &in);
  CHECK(in.dropped_total > 0);
  CHECK_EQ(in.edges + in.dropped_total, pushed);  // every edge is either delivered or counted lost
  CHECK(in.counters_in_order);
  CHECK_EQ(in.seq_gaps, 0);
  // one more edge on input 0, alone: it waits at most flush_ticks for company, and its counter
  // counted the lost ones too
  sb_box_on_input_edge(&box, 0, 1, t + 2000000);
  CHECK_EQ(fake_host_read(&host, &box, t + 2000000 + 4000, 4096, collect, &in), 0);
  CHECK_EQ(fake_host_read(&host, &box, t + 2000000 + 5000, 4096, collect, &in), 1);
  CHECK_EQ(in.last_counter[0], pushed / 2);
}

void test_box(void) {
  hello_configure_start_ping();
  bad_requests();
  bursts_beyond_the_link();
}
