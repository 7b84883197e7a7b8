/* The firmware core's tests: on the host (ctest) and cross-built for Cortex-M3 under QEMU. */
#include <stdio.h>
#include <stdlib.h>

#include "sb_test.h"

int sb_test_failures = 0;

int main(void) {
  test_protocol();
  test_clock_and_queue();
  test_led_code();
  test_trigger();
  test_box();
  test_usb();
  printf("%s: %d failure(s)\n", sb_test_failures ? "FAILED" : "passed", sb_test_failures);
  fflush(stdout);
  exit(sb_test_failures ? 1 : 0);  // picolibc's Cortex-M start code does not exit when main returns

}
