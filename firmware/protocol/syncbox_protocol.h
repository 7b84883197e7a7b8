/* The sync box's wire protocol: one source of truth for the firmware and the host link.
 *
 * A frame on the wire is a packet, COBS-encoded, followed by one 0x00 delimiter, so the same byte
 * stream works over USB bulk, a UART or a socket, and a receiver that starts mid-stream (or
 * loses bytes) resynchronises at the next 0x00.
 *
 *   packet = type u8 | seq u16 | length u8 | payload[length] | crc u16
 *
 * Little-endian throughout. `seq` counts the frames one side has sent (each direction on its
 * own), so a receiver sees a gap as lost frames. The CRC is CRC-16/CCITT-FALSE (poly 0x1021,
 * init 0xFFFF) over type..payload. The protocol version is in HELLO_REPLY; a host refuses a box
 * whose major version it does not know.
 */
#ifndef SYNCBOX_PROTOCOL_H
#define SYNCBOX_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SB_PROTOCOL_VERSION 1
#define SB_HEADER_BYTES 4
#define SB_CRC_BYTES 2
#define SB_MAX_PAYLOAD 240
#define SB_MAX_PACKET (SB_HEADER_BYTES + SB_MAX_PAYLOAD + SB_CRC_BYTES)
/* COBS adds one byte per 254 and the delimiter one more. */
#define SB_MAX_FRAME (SB_MAX_PACKET + SB_MAX_PACKET / 254 + 2)

/* The USB identity (pid.codes test range until the box has its own). */
#define SB_USB_VENDOR_ID 0x1209
#define SB_USB_PRODUCT_ID 0x5B01
#define SB_USB_EP_OUT 0x01
#define SB_USB_EP_IN 0x81

/* Message types: host -> box below 0x80, box -> host from 0x80. */
enum sb_type {
  SB_HELLO = 0x01,      /* empty; the box answers HELLO_REPLY */
  SB_CONFIGURE = 0x02,  /* sb_output_config: one trigger output */
  SB_START = 0x03,      /* empty: triggers and edge reports on */
  SB_STOP = 0x04,       /* empty */
  SB_PING = 0x05,       /* sb_ping */
  SB_GET_STATUS = 0x06, /* empty; the box answers STATUS */
  SB_SET_LED = 0x07,    /* sb_led_config */

  SB_HELLO_REPLY = 0x81, /* sb_hello_reply */
  SB_ACK = 0x82,         /* sb_ack */
  SB_EDGES = 0x83,       /* sb_edges_header + count x sb_edge */
  SB_PONG = 0x84,        /* sb_pong */
  SB_STATUS = 0x85,      /* sb_status */
  SB_ERROR = 0x86        /* sb_error */
};

/* Why a request was refused or a frame dropped (ACK status, ERROR code). */
enum sb_code {
  SB_OK = 0,
  SB_ERR_CRC = 1,        /* a frame whose checksum failed */
  SB_ERR_TOO_LONG = 2,   /* more bytes than SB_MAX_FRAME before a delimiter */
  SB_ERR_FRAMING = 3,    /* bad COBS, or a length field that disagrees with the packet */
  SB_ERR_TYPE = 4,       /* a type the receiver does not know */
  SB_ERR_PAYLOAD = 5,    /* the payload has the wrong size for its type */
  SB_ERR_ARGUMENT = 6,   /* a value out of range (output number, rate ratio, ...) */
  SB_ERR_STATE = 7       /* not now (configure while running) */
};

/* Channel numbers in edge reports: inputs are 0..n_inputs-1 (mocap sync out, camera strobes);
 * the box's own trigger outputs are reported as SB_OUTPUT_CHANNEL(k). */
#define SB_OUTPUT_CHANNEL(k) ((uint8_t)(0x80u | (k)))
#define SB_EDGE_RISING 0x01u

enum sb_output_mode {
  SB_OUTPUT_OFF = 0,
  SB_OUTPUT_FOLLOW = 1, /* mul/div x the rate of input `input`, at `phase_ticks` after its edge */
  SB_OUTPUT_FREE = 2    /* every `period_ticks`, from the box's clock */
};

/* Payloads, in wire order (every field little-endian; sizes in SB_*_BYTES). */
typedef struct {
  uint8_t protocol_version, n_inputs, n_outputs, flags;
  uint32_t timer_hz;        /* box clock ticks per second */
  uint32_t firmware_version; /* major << 16 | minor << 8 | patch */
  uint32_t box_id;
} sb_hello_reply;
#define SB_HELLO_REPLY_BYTES 16

typedef struct {
  uint8_t output, mode, input, reserved;
  uint16_t mul, div;         /* output rate = input rate x mul / div (FOLLOW) */
  int32_t phase_ticks;       /* output edge after the input edge it locks to [ticks] */
  uint32_t pulse_ticks;      /* high time of each pulse [ticks] */
  uint32_t period_ticks;     /* FREE mode's period [ticks] */
} sb_output_config;
#define SB_OUTPUT_CONFIG_BYTES 20

typedef struct {
  uint8_t enable, output; /* the LED shows the frame code of trigger output `output` */
} sb_led_config;
#define SB_LED_CONFIG_BYTES 2

typedef struct {
  uint32_t ping_id;
} sb_ping;
#define SB_PING_BYTES 4

typedef struct {
  uint32_t ping_id;
  uint64_t rx_ticks; /* box clock when the ping's last byte arrived */
  uint64_t tx_ticks; /* box clock when the pong was queued */
} sb_pong;
#define SB_PONG_BYTES 20

typedef struct {
  uint8_t type, code; /* the request acknowledged, SB_OK or why not */
} sb_ack;
#define SB_ACK_BYTES 2

typedef struct {
  uint8_t code, about_type; /* enum sb_code; the type it concerns (0: a frame we could not read) */
  uint16_t about_seq;
} sb_error;
#define SB_ERROR_BYTES 4

typedef struct {
  uint32_t dropped_total; /* edges lost so far (the queue was full); each channel's counter still counts them */
  uint8_t count;
} sb_edges_header;
#define SB_EDGES_HEADER_BYTES 5

typedef struct {
  uint8_t channel, flags; /* SB_EDGE_RISING */
  uint32_t counter;       /* edges on this channel since start (the low 32 bits) */
  uint64_t t_ticks;       /* box clock */
} sb_edge;
#define SB_EDGE_BYTES 14
#define SB_MAX_EDGES_PER_FRAME ((SB_MAX_PAYLOAD - SB_EDGES_HEADER_BYTES) / SB_EDGE_BYTES)

typedef struct {
  uint32_t rx_frames, rx_bad_crc, rx_too_long, rx_bad_framing, rx_unknown, rx_seq_gaps;
  uint32_t edges_dropped;
  uint32_t triggers_missed; /* trigger deadlines that passed before they could be set */
  uint8_t running, locked;  /* bit k of locked: output k follows its input */
  int32_t phase_error_ticks; /* last input edge against its prediction (output 0's loop) */
} sb_status;
#define SB_STATUS_BYTES 38

/* ---- framing (sb_frame.c) ---------------------------------------------------------------- */

uint16_t sb_crc16(const uint8_t* data, size_t n);
/* COBS-encodes `n` bytes into `out` (capacity >= n + n / 254 + 1); returns the encoded size. */
size_t sb_cobs_encode(const uint8_t* in, size_t n, uint8_t* out);
/* Decodes one COBS block (no delimiter) into `out` (capacity >= n); returns its size, or -1. */
int sb_cobs_decode(const uint8_t* in, size_t n, uint8_t* out);

/* Writes one whole frame (packet, COBS, delimiter) into `out` (capacity SB_MAX_FRAME);
 * returns its size, or 0 if `length` > SB_MAX_PAYLOAD. */
size_t sb_frame_write(uint8_t type, uint16_t seq, const uint8_t* payload, uint8_t length, uint8_t* out);

/* A receiver's state: bytes in, whole checked packets out. */
typedef struct {
  uint8_t buf[SB_MAX_FRAME];
  size_t used;
  int overflowed; /* discarding until the next delimiter */
} sb_reader;

typedef struct {
  uint8_t type;
  uint16_t seq;
  uint8_t length;
  uint8_t payload[SB_MAX_PAYLOAD];
} sb_packet;

void sb_reader_init(sb_reader* r);
/* Feeds bytes from `*in` (advancing it, up to `end`) until a frame ends. Returns SB_OK with
 * `*out` filled when a packet was read, an sb_code when a frame was bad (dropped), or -1 when
 * the bytes ran out first. Call again until it returns -1. */
int sb_reader_feed(sb_reader* r, const uint8_t** in, const uint8_t* end, sb_packet* out);

/* ---- payloads (sb_messages.c): pack into / unpack from little-endian bytes --------------- */

size_t sb_pack_hello_reply(const sb_hello_reply* m, uint8_t* out);
int sb_unpack_hello_reply(const uint8_t* in, size_t n, sb_hello_reply* m);
size_t sb_pack_output_config(const sb_output_config* m, uint8_t* out);
int sb_unpack_output_config(const uint8_t* in, size_t n, sb_output_config* m);
size_t sb_pack_led_config(const sb_led_config* m, uint8_t* out);
int sb_unpack_led_config(const uint8_t* in, size_t n, sb_led_config* m);
size_t sb_pack_ping(const sb_ping* m, uint8_t* out);
int sb_unpack_ping(const uint8_t* in, size_t n, sb_ping* m);
size_t sb_pack_pong(const sb_pong* m, uint8_t* out);
int sb_unpack_pong(const uint8_t* in, size_t n, sb_pong* m);
size_t sb_pack_ack(const sb_ack* m, uint8_t* out);
int sb_unpack_ack(const uint8_t* in, size_t n, sb_ack* m);
size_t sb_pack_error(const sb_error* m, uint8_t* out);
int sb_unpack_error(const uint8_t* in, size_t n, sb_error* m);
size_t sb_pack_status(const sb_status* m, uint8_t* out);
int sb_unpack_status(const uint8_t* in, size_t n, sb_status* m);
/* EDGES: the header, then `count` edges; unpack checks n == header + count x edge. */
size_t sb_pack_edges(const sb_edges_header* h, const sb_edge* edges, uint8_t* out);
int sb_unpack_edges(const uint8_t* in, size_t n, sb_edges_header* h, sb_edge* edges /* SB_MAX_EDGES_PER_FRAME */);

#ifdef __cplusplus
}
#endif
#endif
