/*
 * board.c -- the C device on a Cortex-M4F board: a porting template with the register addresses of
 * an STM32F407 (RM0090). It wires pc_device to
 *   - two quadrature encoders in timer encoder mode: TIM2 (32 bit) at D1, TIM3 (16 bit, extended here)
 *     at D2; counted from zero at boot, with the pendulum hanging at rest (protocol section 7.1);
 *   - the amplifier input through DAC channel 1 (12 bit, mid-scale = 0 V; an external stage maps
 *     0..3.3 V to -u_max..+u_max), the motor current through ADC1 (an external shunt amplifier);
 *   - the host through USART2 at 921600 baud (receive interrupt into a ring, transmit polled);
 *   - SysTick for the sample period (reloaded whenever pc_device_period() changes).
 * board_init_peripherals() must enable the clocks and configure the pins, the timers' encoder mode,
 * the DAC, the ADC and the USART for the actual board: that part is hardware-specific and is left to
 * whoever ports it (docs/firmware.md). The rest compiles and is sized by `make cortex-m`.
 */
#include "../pendcon_device.h"

#define REG(a) (*(volatile uint32_t *)(a))
#define TIM2_CNT REG(0x40000024u)
#define TIM3_CNT REG(0x40000424u)
#define DAC_DHR12R1 REG(0x40007408u)
#define ADC1_DR REG(0x4001204Cu)
#define USART2_SR REG(0x40004400u)
#define USART2_DR REG(0x40004404u)
#define SYST_CSR REG(0xE000E010u)
#define SYST_RVR REG(0xE000E014u)
#define SYST_CVR REG(0xE000E018u)
#define SR_RXNE (1u << 5)
#define SR_TXE (1u << 7)

#define CORE_HZ 168000000.0        /* [Hz] SysTick runs on the core clock */
#define U_MAX 10.0                 /* [V] amplifier input range */
#define AMPS_PER_COUNT (20.0f / 4096.0f)  /* [A / ADC count] of the current shunt stage, offset mid-scale */
#define RX_RING 1024u

static pc_device dev;
static volatile uint8_t rx_ring[RX_RING];
static volatile uint32_t rx_head, rx_tail;
static volatile uint32_t ticks_due;
static uint16_t tim3_last;
static int32_t tim3_ext;

void board_init_peripherals(void);
void SysTick_Handler(void);
void USART2_IRQHandler(void);

void SysTick_Handler(void) { ticks_due++; }

void USART2_IRQHandler(void)
{
    while (USART2_SR & SR_RXNE) {
        uint8_t b = (uint8_t)USART2_DR;
        if (rx_head - rx_tail < RX_RING) {
            rx_ring[rx_head % RX_RING] = b;
            rx_head++;
        }
    }
}

static void enc_read(void *ctx, int32_t *phi, int32_t *delta)
{
    uint16_t c = (uint16_t)TIM3_CNT;
    (void)ctx;
    tim3_ext += (int16_t)(c - tim3_last);      /* 16-bit counter: unwrap */
    tim3_last = c;
    *phi = (int32_t)TIM2_CNT;
    *delta = tim3_ext;
}

static void dac_write(float u)
{
    int32_t v = (int32_t)(2048.0f + u * (2047.0f / (float)U_MAX));
    if (v < 0) v = 0;
    if (v > 4095) v = 4095;
    DAC_DHR12R1 = (uint32_t)v;
}

static float out_apply(void *ctx, float u)
{
    (void)ctx;
    dac_write(u);
    return ((float)(ADC1_DR & 0xFFFu) - 2048.0f) * AMPS_PER_COUNT;
}

static void out_off(void *ctx) { (void)ctx; dac_write(0.0f); }

static void set_period(void *ctx, double ts)
{
    (void)ctx;
    SYST_RVR = (uint32_t)(ts * CORE_HZ + 0.5) - 1u;
    SYST_CVR = 0;
}

__attribute__((weak)) void board_init_peripherals(void)
{
    /* board-specific: RCC clocks to 168 MHz, GPIO alternate functions, TIM2/TIM3 encoder mode,
       DAC channel 1, ADC1 continuous conversion, USART2 921600 8N1 with the RXNE interrupt */
}

int main(void)
{
    static const pc_config cfg = {8192, U_MAX, 1e-3, 1e-4, "pendcon-m4"};
    pc_plant plant = {enc_read, out_apply, out_off, 0, set_period, 0};
    uint8_t buf[64];
    board_init_peripherals();
    out_off(0);
    tim3_last = (uint16_t)TIM3_CNT;
    SYST_CSR = 0x7u;                           /* core clock, interrupt, enable */
    pc_device_init(&dev, &cfg, &plant);
    for (;;) {
        uint32_t n = 0;
        while (rx_tail != rx_head && n < sizeof buf) {
            buf[n++] = rx_ring[rx_tail % RX_RING];
            rx_tail++;
        }
        if (n)
            pc_device_rx(&dev, buf, n);        /* commands first: they act in the next period */
        if (ticks_due) {
            ticks_due--;
            pc_device_tick(&dev);
        }
        if (USART2_SR & SR_TXE) {
            uint8_t b;
            if (pc_device_tx(&dev, &b, 1))
                USART2_DR = b;
        }
    }
}
