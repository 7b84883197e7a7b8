/* A tiny test harness that runs the same on the host and under QEMU (semihosting printf). */
#ifndef SB_TEST_H
#define SB_TEST_H
#include <stdio.h>

extern int sb_test_failures;
#define CHECK(cond)                                                          \
  do {                                                                       \
    if (!(cond)) {                                                           \
      ++sb_test_failures;                                                    \
      printf("%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);        \
    }                                                                        \
  } while (0)
#define CHECK_EQ(a, b)                                                               \
  do {                                                                               \
    long long va_ = (long long)(a), vb_ = (long long)(b);                            \
    if (va_ != vb_) {                                                                \
      ++sb_test_failures;                                                            \
      printf("%s:%d: CHECK_EQ failed: %s = %lld, %s = %lld\n", __FILE__, __LINE__, #a, va_, #b, vb_); \
    }                                                                                \
  } while (0)

/* Long simulations are shortened under QEMU (SB_TEST_QUICK): the same code, fewer seconds. */
#ifdef SB_TEST_QUICK
#define SB_TEST_SECONDS(host, quick) (quick)
#else
#define SB_TEST_SECONDS(host, quick) (host)
#endif

void test_protocol(void);
void test_clock_and_queue(void);
void test_led_code(void);
void test_trigger(void);
void test_box(void);
void test_usb(void);
#endif
