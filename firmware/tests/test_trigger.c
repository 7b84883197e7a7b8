/* Camera triggers phase-locked to a drifting 100 Hz mocap sync: the error of every pulse
 * against where it should be on the input's true timeline. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fake_hal.h"
#include "sb_test.h"

#define TIMER_HZ 1000000.0
#define INPUT_HZ 100.0
#define PI 3.14159265358979

/* The input's phase [edges] at box time t [s]: 50 ppm fast, wandering +-5 ppm over a minute. */
static double input_phase(double t) {
  const double wander_edges = INPUT_HZ * 5e-6 * 60.0 / (2 * PI);
  return INPUT_HZ * (1 + 50e-6) * t + wander_edges * sin(2 * PI * t / 60.0);
}
/* The box time at input position x (a fractional edge number): phase(t) = x, by Newton. */
static double input_time(double x) {
  double t = x / INPUT_HZ;
  for (int i = 0; i < 4; ++i) {
    const double slope = INPUT_HZ * (1 + 50e-6) + INPUT_HZ * 5e-6 * cos(2 * PI * t / 60.0);
    t -= (input_phase(t) - x) / slope;
  }
  return t;
}

typedef struct {
  sb_box* box;
  uint32_t pulses[SB_MAX_OUTPUTS];
  double* errors_us[SB_MAX_OUTPUTS];
  uint32_t capacity;
} pulse_log;

static void on_fire(void* ctx, uint8_t output, uint64_t t) {
  pulse_log* log = ctx;
  const sb_trigger* tr = &log->box->outputs[output];
  const uint32_t j = tr->next_pulse;  // the pulse about to be counted as fired
  // the edge the box counts as c is the simulation's edge c + 1 (it starts from edge 1)
  const double position = tr->n0 + 1 + (double)j * tr->config.div / tr->config.mul;
  const double ideal_ticks = input_time(position) * TIMER_HZ + tr->config.phase_ticks;
  if (log->pulses[output] < log->capacity) log->errors_us[output][log->pulses[output]] = ((double)t - ideal_ticks) / TIMER_HZ * 1e6;
  ++log->pulses[output];
}

static int by_abs(const void* a, const void* b) {
  const double x = fabs(*(const double*)a), y = fabs(*(const double*)b);
  return x < y ? -1 : x > y;
}

static void configure_output(fake_host* host, sb_box* box, uint8_t output, uint16_t mul, uint16_t div, int32_t phase) {
  const sb_output_config c = {output, SB_OUTPUT_FOLLOW, 0, 0, mul, div, phase, 500, 0};
  uint8_t p[SB_OUTPUT_CONFIG_BYTES];
  fake_host_send(host, box, SB_CONFIGURE, p, (uint8_t)sb_pack_output_config(&c, p), 0);
}

static void phase_lock(void) {
  static sb_box box;
  fake_board board;
  const sb_hal hal = fake_hal(&board);
  const sb_hello_reply id = {0, 2, 2, 0, (uint32_t)TIMER_HZ, 0x000100, 1};
  sb_box_init(&box, &hal, &id);
  fake_host host;
  fake_host_init(&host);
  configure_output(&host, &box, 0, 3, 10, 1000);  // 30 fps, 1 ms after the sync edge
  configure_output(&host, &box, 1, 3, 5, 0);      // 60 fps, on the sync edge itself (predicted)
  fake_host_send(&host, &box, SB_START, NULL, 0, 0);
  fake_host_read(&host, &box, 0, 4096, NULL, NULL);

  const int seconds = SB_TEST_SECONDS(600, 60);
  pulse_log log;
  memset(&log, 0, sizeof log);
  log.box = &box;
  log.capacity = (uint32_t)(seconds * 61);
  for (int k = 0; k < 2; ++k) log.errors_us[k] = malloc(sizeof(double) * log.capacity);
  uint32_t edges = 0;
  for (uint32_t n = 1;; ++n) {
    const double t = input_time(n);
    if (t > seconds) break;
    const uint64_t captured = (uint64_t)floor(t * TIMER_HZ);  // input capture: the tick the edge fell in
    fake_fire_due(&board, &box, captured, on_fire, &log);
    sb_box_on_input_edge(&box, 0, 1, captured);
    ++edges;
    if (n % 64 == 0) fake_host_read(&host, &box, captured, 4096, NULL, NULL);
  }
  CHECK(sb_trigger_locked(&box.outputs[0]) && sb_trigger_locked(&box.outputs[1]));
  CHECK_EQ(box.status.triggers_missed, 0);
  static const char* names[2] = {"30 fps, 1 ms after", "60 fps, on the edge"};
  for (int k = 0; k < 2; ++k) {
    const uint32_t n = log.pulses[k] < log.capacity ? log.pulses[k] : log.capacity;
    const double expected = (edges - SB_LOCK_EDGES) * (k == 0 ? 0.3 : 0.6);
    CHECK(n > expected - 3 && n < expected + 3);
    qsort(log.errors_us[k], n, sizeof(double), by_abs);
    const double p99 = fabs(log.errors_us[k][(size_t)(0.99 * (n - 1))]), worst = fabs(log.errors_us[k][n - 1]);
    // one tick of capture quantisation (1 us) and of the output compare is the floor
    printf("trigger phase error, %s, %d s of 100 Hz input 50 ppm fast +-5 ppm: p99 %.2f us, max %.2f us (%u pulses)\n",
           names[k], seconds, p99, worst, (unsigned)n);
    CHECK(p99 < 2.0);
    CHECK(worst < 3.0);
    free(log.errors_us[k]);
  }
}

static void relock_after_a_new_input(void) {
  sb_trigger t;
  const sb_output_config c = {0, SB_OUTPUT_FOLLOW, 0, 0, 1, 1, 0, 100, 0};
  sb_trigger_init(&t, &c);
  uint32_t n = 0;
  for (; n < 20; ++n) sb_trigger_on_input(&t, n, 1000000 + 10000ull * n);
  CHECK(sb_trigger_locked(&t));
  CHECK(llabs(t.period_q16 - 10000ll * 65536) < 65536 / 100);
  // the sync source changes to 60 Hz: three outliers, then the loop starts again and locks to it
  uint64_t at = 1000000 + 10000ull * n;
  for (int i = 0; i < 30; ++i, ++n) sb_trigger_on_input(&t, n, at += 16667);
  CHECK(sb_trigger_locked(&t));
  CHECK(llabs(t.period_q16 - 16667ll * 65536) < 65536);
  // a gap of 5 missing edges is bridged without a restart
  const int seen = t.edges_seen;
  n += 5;
  at += 6 * 16667;
  CHECK(sb_trigger_on_input(&t, n, at));
  CHECK_EQ(t.edges_seen, seen);
}

void test_trigger(void) {
  phase_lock();
  relock_after_a_new_input();
}
