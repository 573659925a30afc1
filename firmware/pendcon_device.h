/*
 * pendcon_device.h -- the PendCon rig's device side (wire protocol version 1, docs/rig-protocol.md)
 * as a portable C99 module: the frame reader, every message, the state machine and the safety rules.
 *
 * No dynamic memory, no OS calls, no global state: everything lives in one pc_device the caller
 * allocates (statically). The caller provides
 *   - the plant (pc_plant): read both encoders, apply the output for one period, optionally put a
 *     simulated pendulum at an equilibrium;
 *   - the clock: pc_device_tick() once per sample period (pc_device_period() says which);
 *   - the link: bytes in with pc_device_rx(), bytes out with pc_device_tx(), and
 *     pc_device_disconnect() when the transport says the host left (TCP closed, USB DTR dropped).
 * Frames received are handled inside pc_device_rx(), so call it before pc_device_tick(): a command
 * received during a period takes effect in the next one (protocol section 5.1).
 *
 * Assumes IEEE-754 float and double (every Cortex-M and desktop CPU); byte order is handled here.
 * Sign conventions: phi lower link from hanging (pi = upright), delta = psi - phi, u amplifier input [V].
 */
#ifndef PENDCON_DEVICE_H
#define PENDCON_DEVICE_H

#include <stddef.h>
#include <stdint.h>

#include "pc_frame.h"

#define PC_PROTOCOL_VERSION 1

#ifndef PC_BUFFER_SAMPLES
#define PC_BUFFER_SAMPLES 2000   /* experiment buffer [samples] (40 bytes each) */
#endif
#ifndef PC_MAX_STATES
#define PC_MAX_STATES 16         /* controller states the device can hold */
#endif
#ifndef PC_TX_CAP
#define PC_TX_CAP 4096           /* output ring [bytes] */
#endif
#ifndef PC_DEDUP
#define PC_DEDUP 256             /* answers remembered (protocol section 3.2) */
#endif

/* message types */
enum {
    PC_HELLO = 0x01, PC_HEARTBEAT = 0x02, PC_ARM = 0x03, PC_DISARM = 0x04, PC_ESTOP = 0x05,
    PC_RESET = 0x06, PC_SET_VOLTAGE = 0x07, PC_LOAD_CONTROLLER = 0x08, PC_START = 0x09,
    PC_STOP = 0x0A, PC_RESEND = 0x0B, PC_PING = 0x0C, PC_SIM_PLACE = 0x70,
    PC_INFO = 0x81, PC_ACK = 0x82, PC_NAK = 0x83, PC_SAMPLE = 0x84, PC_EXP_END = 0x85,
    PC_PONG = 0x86, PC_FAULT = 0x87
};
/* NAK codes */
enum {
    PC_E_UNKNOWN = 1, PC_E_PAYLOAD = 2, PC_E_NOT_ARMED = 3, PC_E_LATCHED = 4, PC_E_NOT_FINITE = 5,
    PC_E_RANGE = 6, PC_E_BUSY = 7, PC_E_NO_CONTROLLER = 8, PC_E_NOT_AT_EQ = 9,
    PC_E_UNSUPPORTED = 10, PC_E_ARMED = 11, PC_E_OTHER_HOST = 12
};
/* fault codes */
enum { PC_F_NONE = 0, PC_F_ESTOP = 1, PC_F_ANGLE = 2, PC_F_WATCHDOG = 3, PC_F_CONTROLLER = 4,
       PC_F_DISCONNECT = 5, PC_F_BUTTON = 6 };

/* The plant: what the device drives. apply() outputs u [V] for the coming period and returns the
 * motor current [A] (0 if not measured); output_off() sets the output to 0 at once (between
 * periods); place() (NULL on real hardware) puts a simulated pendulum at rest at equilibrium
 * 0..3 (down-down, up-up, down-up, up-down); set_period() (may be NULL) says the period changes. */
typedef struct {
    void (*read)(void *ctx, int32_t *phi_counts, int32_t *delta_counts);
    float (*apply)(void *ctx, float u);
    void (*output_off)(void *ctx);
    void (*place)(void *ctx, int equilibrium);
    void (*set_period)(void *ctx, double sample_time);
    void *ctx;
} pc_plant;

typedef struct {
    uint16_t counts_per_rev;      /* both encoders */
    double u_max;                 /* [V] the amplifier's limit */
    double idle_sample_time;      /* [s] period outside experiments */
    double min_sample_time;       /* [s] fastest experiment period */
    char name[16];                /* INFO name, NUL-padded */
} pc_config;

typedef struct {                  /* one buffered sample (k is its index); 40 bytes */
    double t;
    uint32_t tick;
    int32_t ref, phi, delta;
    float u, i, d;
    uint8_t flags, fault;
} pc_record;

typedef struct {
    uint16_t seq, len;
    uint8_t type, answer, code, used;
    uint32_t crc;
    double time;
} pc_answer;

typedef struct {
    pc_config cfg;
    pc_plant plant;
    pc_reader rx;
    /* output ring */
    uint8_t tx[PC_TX_CAP];
    uint32_t tx_head, tx_tail;    /* bytes written / read (mod 2^32) */
    uint32_t tx_dropped;
    uint16_t seq;
    /* clock */
    uint32_t tick;
    double time, last_contact;
    /* state */
    uint8_t armed, fault, watchdog_latched;
    double watchdog, u_limit, angle_limit;
    double ref_phi, ref_delta;    /* [rad] angle reference (ARM, START) */
    float u_cmd;
    int32_t ref;
    /* controller */
    uint8_t has_controller, nx;
    double A[PC_MAX_STATES * PC_MAX_STATES], B[PC_MAX_STATES * 2], C[PC_MAX_STATES], D[2], y0[2];
    double x[PC_MAX_STATES], xn[PC_MAX_STATES];
    /* experiment */
    uint8_t running, kind, eq, pending, pend_reason, pend_fault;
    double ts, amplitude, frequency, w0, w1, t_step, disturbance, d_start;
    uint32_t n_samples, k, nbuf;
    pc_record buffer[PC_BUFFER_SAMPLES];
    uint32_t resend_next, resend_end;
    /* duplicate answers */
    pc_answer answers[PC_DEDUP];
    uint16_t answers_next;
} pc_device;

void pc_device_init(pc_device *d, const pc_config *cfg, const pc_plant *plant);
void pc_device_rx(pc_device *d, const uint8_t *data, size_t n);
void pc_device_tick(pc_device *d);
size_t pc_device_tx(pc_device *d, uint8_t *out, size_t max);
void pc_device_disconnect(pc_device *d);
void pc_device_button(pc_device *d);          /* the rig's e-stop button: fault 6 */
double pc_device_period(const pc_device *d);  /* [s] the current sample period */

#endif
