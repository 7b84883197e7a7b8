/* Framing of the sync box protocol: CRC-16, COBS, whole frames, a streaming reader. */
#include <string.h>

#include "syncbox_protocol.h"

uint16_t sb_crc16(const uint8_t* data, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= (uint16_t)(data[i] << 8);
    for (int b = 0; b < 8; ++b) crc = (uint16_t)((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

size_t sb_cobs_encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
      continue;
    }
    out[o++] = in[i];
    if (++code == 0xFF) {  // a full block of 254 non-zero bytes
      out[code_at] = code;
      code_at = o++;
      code = 1;
    }
  }
  out[code_at] = code;
  return o;
}

int sb_cobs_decode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t i = 0, o = 0;
  while (i < n) {
    const uint8_t code = in[i++];
    if (code == 0 || i + code - 1 > n) return -1;
    for (uint8_t k = 1; k < code; ++k) {
      if (in[i] == 0) return -1;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) out[o++] = 0;
  }
  return (int)o;
}

size_t sb_frame_write(uint8_t type, uint16_t seq, const uint8_t* payload, uint8_t length, uint8_t* out) {
  if (length > SB_MAX_PAYLOAD) return 0;
  uint8_t packet[SB_MAX_PACKET];
  packet[0] = type;
  packet[1] = (uint8_t)seq;
  packet[2] = (uint8_t)(seq >> 8);
  packet[3] = length;
  if (length) memcpy(packet + SB_HEADER_BYTES, payload, length);
  const size_t body = SB_HEADER_BYTES + (size_t)length;
  const uint16_t crc = sb_crc16(packet, body);
  packet[body] = (uint8_t)crc;
  packet[body + 1] = (uint8_t)(crc >> 8);
  const size_t n = sb_cobs_encode(packet, body + SB_CRC_BYTES, out);
  out[n] = 0;
  return n + 1;
}

void sb_reader_init(sb_reader* r) {
  r->used = 0;
  r->overflowed = 0;
}

static int sb_reader_finish(sb_reader* r, sb_packet* out) {
  uint8_t packet[SB_MAX_FRAME];
  const int n = sb_cobs_decode(r->buf, r->used, packet);
  r->used = 0;
  if (n < SB_HEADER_BYTES + SB_CRC_BYTES) return SB_ERR_FRAMING;
  const size_t body = (size_t)n - SB_CRC_BYTES;
  const uint16_t crc = (uint16_t)(packet[body] | (packet[body + 1] << 8));
  if (crc != sb_crc16(packet, body)) return SB_ERR_CRC;
  if (packet[3] != body - SB_HEADER_BYTES) return SB_ERR_FRAMING;
  out->type = packet[0];
  out->seq = (uint16_t)(packet[1] | (packet[2] << 8));
  out->length = packet[3];
  memcpy(out->payload, packet + SB_HEADER_BYTES, out->length);
  return SB_OK;
}

int sb_reader_feed(sb_reader* r, const uint8_t** in, const uint8_t* end, sb_packet* out) {
  while (*in < end) {
    const uint8_t byte = *(*in)++;
    if (byte == 0) {
      if (r->overflowed) {
        r->overflowed = 0;
        r->used = 0;
        return SB_ERR_TOO_LONG;
      }
      if (r->used == 0) continue;  // back-to-back delimiters: an idle line, not a frame
      return sb_reader_finish(r, out);
    }
    if (r->overflowed) continue;
    if (r->used == sizeof r->buf) {
      r->overflowed = 1;
      continue;
    }
    r->buf[r->used++] = byte;
  }
  return -1;
}
