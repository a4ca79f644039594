/* Interrupt handlers of the mps2-an386 (CMSDK peripherals), for cortex-m-rt's `device` feature.
   The board module defines the ones it uses; the rest fall back to DefaultHandler. */
PROVIDE(UART0RX = DefaultHandler);
PROVIDE(UART0TX = DefaultHandler);
PROVIDE(UART1RX = DefaultHandler);
PROVIDE(UART1TX = DefaultHandler);
PROVIDE(UART2RX = DefaultHandler);
PROVIDE(UART2TX = DefaultHandler);
PROVIDE(GPIO0ALL = DefaultHandler);
PROVIDE(GPIO1ALL = DefaultHandler);
PROVIDE(TIMER0 = DefaultHandler);
PROVIDE(TIMER1 = DefaultHandler);
PROVIDE(DUALTIMER = DefaultHandler);
PROVIDE(SPI0 = DefaultHandler);
PROVIDE(UARTOVF = DefaultHandler);
