/* The STM32F1 USB peripheral as a usb_dcd (see dcd_stm32f1.c). */
#ifndef SB_DCD_STM32F1_H
#define SB_DCD_STM32F1_H
#include "../../usb/usb_device.h"

const usb_dcd* dcd_stm32f1(void);
void dcd_stm32f1_init(usbd* device);
/* From the main loop: bus resets and finished transfers, handed to the device core. */
void dcd_stm32f1_poll(void);
#endif
