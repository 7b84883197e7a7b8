/* Framing and payloads: CRC, COBS, whole frames, a reader fed garbage and split bytes. */
#include <string.h>

#include "../protocol/syncbox_protocol.h"
#include "sb_test.h"

static void crc_and_cobs(void) {
  CHECK_EQ(sb_crc16((const uint8_t*)"123456789", 9), 0x29B1);  // the CRC-16/CCITT-FALSE check value
  uint8_t in[600], enc[620], dec[620];
  for (int i = 0; i < 600; ++i) in[i] = (uint8_t)(i % 7 == 0 ? 0 : i);  // zeros, and runs past 254 below
  for (size_t n = 0; n <= 600; n += 37) {
    const size_t e = sb_cobs_encode(in, n, enc);
    CHECK(e <= n + n / 254 + 1);
    CHECK(memchr(enc, 0, e) == NULL);
    CHECK_EQ(sb_cobs_decode(enc, e, dec), (int)n);
    CHECK(memcmp(in, dec, n) == 0);
  }
  memset(in, 0x55, sizeof in);  // no zeros at all: blocks of 254
  for (size_t n = 253; n <= 509; ++n) {
    const size_t e = sb_cobs_encode(in, n, enc);
    CHECK_EQ(sb_cobs_decode(enc, e, dec), (int)n);
  }
  const uint8_t bad[] = {5, 1, 2};  // a block longer than the bytes
  CHECK_EQ(sb_cobs_decode(bad, sizeof bad, dec), -1);
}

static int read_one(sb_reader* r, const uint8_t* bytes, size_t n, sb_packet* p) {
  const uint8_t* at = bytes;
  return sb_reader_feed(r, &at, bytes + n, p);
}

static void frames(void) {
  uint8_t payload[SB_MAX_PAYLOAD], frame[SB_MAX_FRAME];
  for (int i = 0; i < SB_MAX_PAYLOAD; ++i) payload[i] = (uint8_t)(i * 3);
  sb_reader r;
  sb_reader_init(&r);
  sb_packet p;
  for (int len = 0; len <= SB_MAX_PAYLOAD; len += 48) {
    const size_t n = sb_frame_write(SB_EDGES, (uint16_t)(1000 + len), payload, (uint8_t)len, frame);
    CHECK(n <= SB_MAX_FRAME);
    CHECK_EQ(frame[n - 1], 0);
    // byte by byte: nothing until the delimiter
    int got = -1;
    for (size_t i = 0; i < n; ++i) {
      got = read_one(&r, frame + i, 1, &p);
      if (i + 1 < n) CHECK_EQ(got, -1);
    }
    CHECK_EQ(got, SB_OK);
    CHECK_EQ(p.type, SB_EDGES);
    CHECK_EQ(p.seq, 1000 + len);
    CHECK_EQ(p.length, len);
    CHECK(memcmp(p.payload, payload, (size_t)len) == 0);
  }
  CHECK_EQ(sb_frame_write(SB_EDGES, 0, payload, 241, frame), 0);

  // a flipped bit: the CRC says so, and the next frame reads
  size_t n = sb_frame_write(SB_PING, 7, payload, 4, frame);
  frame[2] ^= 0x10;
  if (frame[2] == 0) frame[2] = 0x10;
  CHECK_EQ(read_one(&r, frame, n, &p), SB_ERR_CRC);
  n = sb_frame_write(SB_PING, 8, payload, 4, frame);
  CHECK_EQ(read_one(&r, frame, n, &p), SB_OK);
  CHECK_EQ(p.seq, 8);

  // garbage without a delimiter longer than any frame: one TOO_LONG, then back in step
  uint8_t junk[700];
  memset(junk, 0xAB, sizeof junk);
  CHECK_EQ(read_one(&r, junk, sizeof junk, &p), -1);
  const uint8_t zero = 0;
  CHECK_EQ(read_one(&r, &zero, 1, &p), SB_ERR_TOO_LONG);
  CHECK_EQ(read_one(&r, frame, n, &p), SB_OK);
  // a frame too short to hold a header; idle delimiters are not frames
  const uint8_t tiny[] = {0, 0, 2, 7, 0};
  CHECK_EQ(read_one(&r, tiny, sizeof tiny, &p), SB_ERR_FRAMING);
}

static void payloads(void) {
  uint8_t buf[SB_MAX_PAYLOAD];
  const sb_hello_reply h = {SB_PROTOCOL_VERSION, 4, 2, 0, 1000000, 0x010203, 0xCAFE0001};
  sb_hello_reply h2;
  CHECK_EQ(sb_pack_hello_reply(&h, buf), SB_HELLO_REPLY_BYTES);
  CHECK_EQ(sb_unpack_hello_reply(buf, SB_HELLO_REPLY_BYTES, &h2), SB_OK);
  CHECK(h2.timer_hz == h.timer_hz && h2.box_id == h.box_id && h2.n_outputs == 2 && h2.firmware_version == 0x010203);
  CHECK_EQ(sb_unpack_hello_reply(buf, SB_HELLO_REPLY_BYTES - 1, &h2), SB_ERR_PAYLOAD);

  const sb_output_config c = {1, SB_OUTPUT_FOLLOW, 0, 0, 3, 10, -250, 1000, 0};
  sb_output_config c2;
  CHECK_EQ(sb_pack_output_config(&c, buf), SB_OUTPUT_CONFIG_BYTES);
  CHECK_EQ(sb_unpack_output_config(buf, SB_OUTPUT_CONFIG_BYTES, &c2), SB_OK);
  CHECK(c2.phase_ticks == -250 && c2.mul == 3 && c2.div == 10 && c2.pulse_ticks == 1000);

  const sb_pong g = {42, 0x123456789ABCull, 0x123456789ABDull};
  sb_pong g2;
  CHECK_EQ(sb_pack_pong(&g, buf), SB_PONG_BYTES);
  CHECK_EQ(sb_unpack_pong(buf, SB_PONG_BYTES, &g2), SB_OK);
  CHECK(g2.rx_ticks == g.rx_ticks && g2.tx_ticks == g.tx_ticks && g2.ping_id == 42);

  sb_status s;
  memset(&s, 0, sizeof s);
  s.rx_bad_crc = 3;
  s.edges_dropped = 77;
  s.phase_error_ticks = -5;
  s.locked = 1;
  sb_status s2;
  CHECK_EQ(sb_pack_status(&s, buf), SB_STATUS_BYTES);
  CHECK_EQ(sb_unpack_status(buf, SB_STATUS_BYTES, &s2), SB_OK);
  CHECK(s2.rx_bad_crc == 3 && s2.edges_dropped == 77 && s2.phase_error_ticks == -5 && s2.locked == 1);

  sb_edge e[SB_MAX_EDGES_PER_FRAME], e2[SB_MAX_EDGES_PER_FRAME];
  for (int i = 0; i < SB_MAX_EDGES_PER_FRAME; ++i) {
    e[i].channel = (uint8_t)(i % 2 ? SB_OUTPUT_CHANNEL(0) : 1);
    e[i].flags = SB_EDGE_RISING;
    e[i].counter = 0xFFFFFFF0u + (uint32_t)i;
    e[i].t_ticks = 1000000ull * (uint64_t)i + 0xFFFFFFFFull;
  }
  const sb_edges_header eh = {9, SB_MAX_EDGES_PER_FRAME};
  sb_edges_header eh2;
  const size_t n = sb_pack_edges(&eh, e, buf);
  CHECK(n <= SB_MAX_PAYLOAD);
  CHECK_EQ(sb_unpack_edges(buf, n, &eh2, e2), SB_OK);
  CHECK(eh2.count == SB_MAX_EDGES_PER_FRAME && eh2.dropped_total == 9);
  CHECK(e2[5].counter == e[5].counter && e2[5].t_ticks == e[5].t_ticks && e2[5].channel == e[5].channel);
  CHECK_EQ(sb_unpack_edges(buf, n - 1, &eh2, e2), SB_ERR_PAYLOAD);  // a count that disagrees with the size
}

void test_protocol(void) {
  crc_and_cobs();
  frames();
  payloads();
}
