/*
 * pendcon_device.c -- the PendCon rig's device side, protocol version 1 (see pendcon_device.h and
 * docs/rig-protocol.md; section numbers below refer to that document).
 */
#include "pendcon_device.h"

#include <math.h>
#include <string.h>

#define PC_PI 3.14159265358979323846
#define PI_F32 ((double)(float)PC_PI)          /* 3.14159274: the largest angle_limit (7.2) */
#define START_WINDOW 0.1                        /* [rad] START needs the pendulum this close (7.9) */
#define DEDUP_WINDOW 10.0                       /* [s] (3.2) */
#define RESEND_MAX 1000u
#define SAMPLE_LEN 42
#define TX_RESERVE 1024u                        /* ring bytes kept free for answers */

static const double EQ_PHI[4] = {0.0, PC_PI, 0.0, PC_PI};
static const double EQ_DELTA[4] = {0.0, 0.0, PC_PI, PC_PI};

enum { K_STEP = 1, K_SINE, K_CHIRP, K_CLOSED, K_FREE, K_HOST };
enum { FL_ARMED = 0x01, FL_ESTOP = 0x02, FL_WATCHDOG = 0x04, FL_RUNNING = 0x08, FL_CLAMPED = 0x10,
       FL_HOST = 0x20, FL_SIM = 0x40 };

/* ---------------------------------------------------------------- output ring */
static uint32_t tx_free(const pc_device *d) { return PC_TX_CAP - (d->tx_head - d->tx_tail); }

static void tx_put(pc_device *d, const uint8_t *p, size_t n)
{
    while (n--) {
        d->tx[d->tx_head % PC_TX_CAP] = *p++;
        d->tx_head++;
    }
}

/* Queue a frame; a droppable one (stream samples) only if TX_RESERVE bytes stay free after it. */
static void emit(pc_device *d, uint8_t type, const uint8_t *payload, uint16_t len, int droppable)
{
    uint8_t hdr[6], crc[4];
    uint32_t need = (uint32_t)len + PC_FRAME_OVERHEAD + (droppable ? TX_RESERVE : 0u);
    uint32_t c;
    if (tx_free(d) < need) {
        d->tx_dropped++;
        return;
    }
    d->seq = (uint16_t)(d->seq + 1);
    hdr[0] = PC_START_BYTE;
    pc_wr16(hdr + 1, len);
    pc_wr16(hdr + 3, d->seq);
    hdr[5] = type;
    c = pc_crc32(pc_crc32(0, hdr + 1, 5), payload, len);
    pc_wr32(crc, c);
    tx_put(d, hdr, 6);
    tx_put(d, payload, len);
    tx_put(d, crc, 4);
}

static void pack_record(uint8_t *b, const pc_record *r, int32_t k)
{
    uint8_t *p = b;
    p = pc_wr32(p, r->tick);
    p = pc_wrf64(p, r->t);
    p = pc_wr32(p, (uint32_t)k);
    p = pc_wr32(p, (uint32_t)r->ref);
    p = pc_wr32(p, (uint32_t)r->phi);
    p = pc_wr32(p, (uint32_t)r->delta);
    p = pc_wrf32(p, r->u);
    p = pc_wrf32(p, r->i);
    p = pc_wrf32(p, r->d);
    p[0] = r->flags;
    p[1] = r->fault;
}

size_t pc_device_tx(pc_device *d, uint8_t *out, size_t max)
{
    size_t n = 0;
    uint8_t b[SAMPLE_LEN];
    while (d->resend_next < d->resend_end && tx_free(d) >= SAMPLE_LEN + PC_FRAME_OVERHEAD + TX_RESERVE) {
        pack_record(b, &d->buffer[d->resend_next], (int32_t)d->resend_next);
        d->resend_next++;
        emit(d, PC_SAMPLE, b, SAMPLE_LEN, 0);
    }
    while (n < max && d->tx_tail != d->tx_head) {
        out[n++] = d->tx[d->tx_tail % PC_TX_CAP];
        d->tx_tail++;
    }
    return n;
}

/* ---------------------------------------------------------------- answers */
static void ack(pc_device *d, uint16_t seq)
{
    uint8_t b[3];
    pc_wr16(b, seq);
    b[2] = 0;
    emit(d, PC_ACK, b, 3, 0);
}

static const char *nak_text(uint8_t code)
{
    switch (code) {
    case PC_E_UNKNOWN: return "unknown message type";
    case PC_E_PAYLOAD: return "bad payload: wrong length for this type";
    case PC_E_NOT_ARMED: return "not armed";
    case PC_E_LATCHED: return "fault latched: RESET, then ARM";
    case PC_E_NOT_FINITE: return "value not finite";
    case PC_E_RANGE: return "value out of range";
    case PC_E_BUSY: return "busy: an experiment is running";
    case PC_E_NO_CONTROLLER: return "no controller loaded";
    case PC_E_NOT_AT_EQ: return "not at the experiment's equilibrium";
    case PC_E_UNSUPPORTED: return "unsupported on this device";
    case PC_E_ARMED: return "refused while armed: DISARM first";
    case PC_E_OTHER_HOST: return "another host is connected";
    default: return "error";
    }
}

static void nak(pc_device *d, uint16_t seq, uint8_t code)
{
    uint8_t b[3 + 64];
    const char *m = nak_text(code);
    size_t n = strlen(m);
    pc_wr16(b, seq);
    b[2] = code;
    memcpy(b + 3, m, n);
    emit(d, PC_NAK, b, (uint16_t)(3 + n), 0);
}

/* Commands are answered ACK/NAK and remembered (3.2): every type but these four (unknown too). */
static int is_command(uint8_t t)
{
    return t != PC_HELLO && t != PC_HEARTBEAT && t != PC_RESEND && t != PC_PING;
}

static pc_answer *find_answer(pc_device *d, uint16_t seq)
{
    unsigned i;
    for (i = 0; i < PC_DEDUP; i++)
        if (d->answers[i].used && d->answers[i].seq == seq)
            return &d->answers[i];
    return 0;
}

static void remember(pc_device *d, const pc_frame *f, uint8_t answer, uint8_t code)
{
    pc_answer *a = find_answer(d, f->seq);
    if (!a) {
        a = &d->answers[d->answers_next];
        d->answers_next = (uint16_t)((d->answers_next + 1) % PC_DEDUP);
    }
    a->used = 1;
    a->seq = f->seq;
    a->type = f->type;
    a->len = f->len;
    a->crc = pc_crc32(0, f->payload, f->len);
    a->answer = answer;
    a->code = code;
    a->time = d->time;
}

/* ---------------------------------------------------------------- state changes */
static void output_off(pc_device *d)
{
    d->armed = 0;
    d->u_cmd = 0.0f;
    if (d->plant.output_off)
        d->plant.output_off(d->plant.ctx);
}

static void end_later(pc_device *d, uint8_t reason, uint8_t fault)
{
    if (d->running && !d->pending) {
        d->pending = 1;
        d->pend_reason = reason;
        d->pend_fault = fault;
    }
}

static void event(pc_device *d, uint8_t code, const char *msg)
{
    uint8_t b[5 + 64];
    size_t n = strlen(msg);
    if (n > 64)
        n = 64;
    b[0] = code;
    pc_wr32(b + 1, d->tick);
    memcpy(b + 5, msg, n);
    emit(d, PC_FAULT, b, (uint16_t)(5 + n), 0);
}

static void latch(pc_device *d, uint8_t code, const char *msg)
{
    output_off(d);
    if (!d->fault) {
        d->fault = code;
        event(d, code, msg);
    }
    end_later(d, 2, code);
}

static double period(const pc_device *d) { return d->running ? d->ts : d->cfg.idle_sample_time; }
double pc_device_period(const pc_device *d) { return period(d); }

static double nearest_pi_multiple(double a) { return PC_PI * floor(a / PC_PI + 0.5); }

static void finish(pc_device *d, uint8_t reason, uint8_t fault)
{
    uint8_t b[6];
    d->running = 0;
    d->pending = 0;
    d->armed = 0;
    d->u_cmd = 0.0f;
    pc_wr32(b, d->nbuf);
    b[4] = reason;
    b[5] = fault;
    emit(d, PC_EXP_END, b, 6, 0);
    if (d->plant.set_period)
        d->plant.set_period(d->plant.ctx, d->cfg.idle_sample_time);
}

void pc_device_disconnect(pc_device *d)
{
    if (d->armed || d->running)
        latch(d, PC_F_DISCONNECT, "host disconnected");
}

void pc_device_button(pc_device *d) { latch(d, PC_F_BUTTON, "e-stop on the device"); }

void pc_device_init(pc_device *d, const pc_config *cfg, const pc_plant *plant)
{
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    d->plant = *plant;
    pc_reader_init(&d->rx);
    d->ref = -1;
    d->watchdog = 0.1;
    d->u_limit = cfg->u_max;
    d->angle_limit = 1.0;
    if (d->plant.set_period)
        d->plant.set_period(d->plant.ctx, cfg->idle_sample_time);
}

/* ---------------------------------------------------------------- commands (section 4.4) */
static int finite_all(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static uint8_t cmd_arm(pc_device *d, const pc_frame *f)
{
    double wd, ul, al;
    int32_t pc, dc;
    double res = 2.0 * PC_PI / d->cfg.counts_per_rev;
    if (f->len != 12)
        return PC_E_PAYLOAD;
    if (d->running)
        return PC_E_BUSY;
    wd = pc_rdf32(f->payload);
    ul = pc_rdf32(f->payload + 4);
    al = pc_rdf32(f->payload + 8);
    if (!isfinite(wd) || !isfinite(ul) || !isfinite(al))
        return PC_E_NOT_FINITE;
    if (!(wd >= (double)(float)(3.0 * d->cfg.idle_sample_time) && wd <= 10.0))
        return PC_E_RANGE;
    if (!(ul > 0.0 && ul <= (double)(float)d->cfg.u_max))
        return PC_E_RANGE;
    if (!(al > 0.0 && al <= PI_F32))
        return PC_E_RANGE;
    if (d->fault)
        return PC_E_LATCHED;
    d->watchdog = wd;
    d->u_limit = ul;
    d->angle_limit = al;
    d->watchdog_latched = 0;
    d->u_cmd = 0.0f;
    d->ref = -1;
    d->plant.read(d->plant.ctx, &pc, &dc);
    d->ref_phi = nearest_pi_multiple(pc * res);
    d->ref_delta = nearest_pi_multiple(dc * res);
    d->last_contact = d->time;
    d->armed = 1;
    return 0;
}

static uint8_t cmd_set_voltage(pc_device *d, const pc_frame *f)
{
    float u;
    if (f->len != 8) {
        d->u_cmd = 0.0f;
        return PC_E_PAYLOAD;
    }
    u = pc_rdf32(f->payload);
    if (!isfinite(u)) {
        d->u_cmd = 0.0f;
        return PC_E_NOT_FINITE;
    }
    if (d->fault)
        return PC_E_LATCHED;
    if (!d->armed)
        return PC_E_NOT_ARMED;
    if (d->running && d->kind != K_HOST)
        return PC_E_BUSY;
    if (fabs((double)u) > d->u_limit) {
        d->u_cmd = 0.0f;
        return PC_E_RANGE;
    }
    d->u_cmd = u;
    d->ref = (int32_t)pc_rd32(f->payload + 4);
    return 0;
}

static uint8_t cmd_load_controller(pc_device *d, const pc_frame *f)
{
    unsigned n, i, count;
    double v;
    if (f->len < 2 || f->payload[1] != 2)
        return PC_E_PAYLOAD;
    n = f->payload[0];
    count = n * n + 2 * n + n + 2 + 2;
    if (f->len != 2 + 8 * count)
        return PC_E_PAYLOAD;
    if (d->running)
        return PC_E_BUSY;
    for (i = 0; i < count; i++) {
        v = pc_rdf64(f->payload + 2 + 8 * i);
        if (!isfinite(v))
            return PC_E_NOT_FINITE;
    }
    if (n > PC_MAX_STATES)
        return PC_E_RANGE;
    {
        const uint8_t *p = f->payload + 2;
        for (i = 0; i < n * n; i++, p += 8) d->A[i] = pc_rdf64(p);
        for (i = 0; i < 2 * n; i++, p += 8) d->B[i] = pc_rdf64(p);
        for (i = 0; i < n; i++, p += 8) d->C[i] = pc_rdf64(p);
        for (i = 0; i < 2; i++, p += 8) d->D[i] = pc_rdf64(p);
        for (i = 0; i < 2; i++, p += 8) d->y0[i] = pc_rdf64(p);
    }
    d->nx = (uint8_t)n;
    d->has_controller = 1;
    return 0;
}

static uint8_t cmd_start(pc_device *d, const pc_frame *f)
{
    const uint8_t *p = f->payload;
    double v[8], ts;
    uint32_t n;
    uint8_t kind, eq;
    int32_t pc, dc;
    double res = 2.0 * PC_PI / d->cfg.counts_per_rev, window;
    int i;
    if (f->len != 78)
        return PC_E_PAYLOAD;
    if (d->running)
        return PC_E_BUSY;
    if (d->fault)
        return PC_E_LATCHED;
    if (!d->armed)
        return PC_E_NOT_ARMED;
    kind = p[0];
    eq = p[1];
    ts = pc_rdf64(p + 2);
    n = pc_rd32(p + 10);
    for (i = 0; i < 8; i++)      /* amplitude frequency w0 w1 t_step disturbance d_start duration */
        v[i] = pc_rdf64(p + 14 + 8 * i);
    if (!isfinite(ts) || !finite_all(v, 7))
        return PC_E_NOT_FINITE;
    if (kind < K_STEP || kind > K_HOST || eq > 3)
        return PC_E_RANGE;
    if (!(ts > 0.0) || ts < d->cfg.min_sample_time || n < 2 || n > PC_BUFFER_SAMPLES)
        return PC_E_RANGE;
    if (kind == K_SINE && !(v[1] > 0.0))
        return PC_E_RANGE;
    if (kind == K_CHIRP && !(v[2] > 0.0 && v[2] < v[3]))
        return PC_E_RANGE;
    if (kind == K_CLOSED && !d->has_controller)
        return PC_E_NO_CONTROLLER;
    d->plant.read(d->plant.ctx, &pc, &dc);
    window = d->angle_limit < START_WINDOW ? d->angle_limit : START_WINDOW;
    if (fabs(pc * res - EQ_PHI[eq]) > window || fabs(dc * res - EQ_DELTA[eq]) > window)
        return PC_E_NOT_AT_EQ;
    d->kind = kind;
    d->eq = eq;
    d->ts = ts;
    d->n_samples = n;
    d->amplitude = v[0];
    d->frequency = v[1];
    d->w0 = v[2];
    d->w1 = v[3];
    d->t_step = v[4];
    d->disturbance = v[5];
    d->d_start = v[6];
    d->k = 0;
    d->nbuf = 0;
    d->resend_next = d->resend_end = 0;
    d->ref_phi = EQ_PHI[eq];
    d->ref_delta = EQ_DELTA[eq];
    memset(d->x, 0, sizeof d->x);
    if (kind == K_HOST) {
        d->u_cmd = 0.0f;
        d->ref = -1;
    }
    d->running = 1;
    d->pending = 0;
    if (d->plant.set_period)
        d->plant.set_period(d->plant.ctx, ts);
    return 0;
}

static uint8_t cmd_sim_place(pc_device *d, const pc_frame *f)
{
    if (f->len != 1)
        return PC_E_PAYLOAD;
    if (f->payload[0] > 3)
        return PC_E_RANGE;
    if (!d->plant.place)
        return PC_E_UNSUPPORTED;
    if (d->running)
        return PC_E_BUSY;
    if (d->armed)
        return PC_E_ARMED;
    d->plant.place(d->plant.ctx, f->payload[0]);
    return 0;
}

static void info(pc_device *d)
{
    uint8_t b[48], *p = b;
    *p++ = PC_PROTOCOL_VERSION;
    *p++ = d->plant.place ? 1 : 0;
    p = pc_wr16(p, d->cfg.counts_per_rev);
    p = pc_wrf64(p, d->cfg.u_max);
    p = pc_wrf64(p, d->cfg.idle_sample_time);
    p = pc_wrf64(p, d->cfg.min_sample_time);
    p = pc_wr32(p, PC_BUFFER_SAMPLES);
    memcpy(p, d->cfg.name, 16);
    emit(d, PC_INFO, b, 48, 0);
}

static void handle(pc_device *d, const pc_frame *f)
{
    uint8_t code = 0;
    pc_answer *seen;
    d->last_contact = d->time;                    /* any valid frame feeds the watchdog (7.6) */
    switch (f->type) {                            /* frames that are not commands (3.1) */
    case PC_HEARTBEAT:
        if (f->len)
            nak(d, f->seq, PC_E_PAYLOAD);
        return;
    case PC_HELLO:
        if (f->len) {
            nak(d, f->seq, PC_E_PAYLOAD);
            return;
        }
        memset(d->answers, 0, sizeof d->answers);  /* a new session (1.3) */
        output_off(d);
        end_later(d, 1, 0);
        d->has_controller = 0;
        d->ref = -1;
        info(d);
        return;
    case PC_PING:
        if (f->len != 8) {
            nak(d, f->seq, PC_E_PAYLOAD);
        } else {
            uint8_t b[12];
            memcpy(b, f->payload, 8);
            pc_wr32(b + 8, d->tick);
            emit(d, PC_PONG, b, 12, 0);
        }
        return;
    case PC_RESEND: {
        uint32_t k0, count;
        if (f->len != 6) {
            nak(d, f->seq, PC_E_PAYLOAD);
            return;
        }
        k0 = pc_rd32(f->payload);
        count = pc_rd16(f->payload + 4);
        if (count < 1 || count > RESEND_MAX || k0 >= d->nbuf) {
            nak(d, f->seq, PC_E_RANGE);
            return;
        }
        d->resend_next = k0;
        d->resend_end = (k0 + count < d->nbuf) ? k0 + count : d->nbuf;
        return;
    }
    default:
        break;
    }
    seen = find_answer(d, f->seq);               /* a resent command: answer again, not re-run (3.2) */
    if (seen && seen->type == f->type && seen->len == f->len && d->time - seen->time < DEDUP_WINDOW
        && seen->crc == pc_crc32(0, f->payload, f->len)) {
        if (seen->answer == PC_ACK)
            ack(d, f->seq);
        else
            nak(d, f->seq, seen->code);
        return;
    }
    switch (f->type) {
    case PC_ARM: code = cmd_arm(d, f); break;
    case PC_DISARM:
        output_off(d);
        end_later(d, 1, 0);
        code = f->len ? PC_E_PAYLOAD : 0;
        break;
    case PC_ESTOP: latch(d, PC_F_ESTOP, "e-stop by the host"); break;   /* whatever its payload */
    case PC_RESET:
        if (f->len)
            code = PC_E_PAYLOAD;
        else if (d->running)
            code = PC_E_BUSY;
        else
            d->fault = 0, d->watchdog_latched = 0;
        break;
    case PC_SET_VOLTAGE: code = cmd_set_voltage(d, f); break;
    case PC_LOAD_CONTROLLER: code = cmd_load_controller(d, f); break;
    case PC_START: code = cmd_start(d, f); break;
    case PC_STOP:
        if (d->running) {
            output_off(d);
            end_later(d, 1, 0);
        }
        code = f->len ? PC_E_PAYLOAD : 0;
        break;
    case PC_SIM_PLACE: code = cmd_sim_place(d, f); break;
    default: code = PC_E_UNKNOWN; break;
    }
    if (code)
        nak(d, f->seq, code);
    else
        ack(d, f->seq);
    if (is_command(f->type))
        remember(d, f, code ? PC_NAK : PC_ACK, code);
}

void pc_device_rx(pc_device *d, const uint8_t *data, size_t n)
{
    pc_frame f;
    pc_reader_feed(&d->rx, data, n);
    while (pc_reader_next(&d->rx, &f))
        handle(d, &f);
}

/* ---------------------------------------------------------------- one sample period (5.1) */
static double waveform(const pc_device *d, double t)
{
    double c;
    switch (d->kind) {
    case K_STEP: return t >= d->t_step - 1e-12 ? d->amplitude : 0.0;
    case K_SINE: return d->amplitude * sin(d->frequency * t);
    case K_CHIRP:
        c = log(d->w1 / d->w0) / (d->n_samples * d->ts);
        return d->amplitude * sin(d->w0 * (exp(c * t) - 1.0) / c);
    default: return 0.0;
    }
}

void pc_device_tick(pc_device *d)
{
    int running = d->running, end = -1, i, j;
    uint8_t end_fault = 0, clamped = 0, flags;
    int32_t pc, dc;
    double res = 2.0 * PC_PI / d->cfg.counts_per_rev, u = 0.0, dist = 0.0;
    float uf, cur;
    pc_record rec;
    uint8_t b[SAMPLE_LEN];
    if (running && d->pending) {                 /* ended by a command: this sample is the last */
        end = d->pend_reason;
        end_fault = d->pend_fault;
    }
    /* 1. watchdog */
    if (d->armed && d->time - d->last_contact > d->watchdog) {
        d->watchdog_latched = 1;
        output_off(d);
        event(d, PC_F_WATCHDOG, "watchdog: host silent");
        if (running && end < 0) {
            end = 2;
            end_fault = PC_F_WATCHDOG;
        }
    }
    /* 2. encoders */
    d->plant.read(d->plant.ctx, &pc, &dc);
    /* 3. angle limit, from the reference */
    if (d->armed && (fabs(pc * res - d->ref_phi) > d->angle_limit
                     || fabs(dc * res - d->ref_delta) > d->angle_limit)) {
        latch(d, PC_F_ANGLE, "angle limit exceeded");
        if (running && end < 0) {
            end = 2;
            end_fault = PC_F_ANGLE;
        }
    }
    /* 4. the output */
    if (d->armed && !d->fault) {
        double t = d->k * d->ts;
        if (!running) {
            u = d->u_cmd;
        } else if (d->kind == K_CLOSED) {
            double e0 = dc * res - d->y0[0], e1 = pc * res - d->y0[1], uc = d->D[0] * e0 + d->D[1] * e1;
            for (i = 0; i < d->nx; i++)
                uc += d->C[i] * d->x[i];
            if (!isfinite(uc)) {
                latch(d, PC_F_CONTROLLER, "controller output not finite");
                if (end < 0) {
                    end = 2;
                    end_fault = PC_F_CONTROLLER;
                }
            } else {
                for (i = 0; i < d->nx; i++) {
                    double s = d->B[2 * i] * e0 + d->B[2 * i + 1] * e1;
                    for (j = 0; j < d->nx; j++)
                        s += d->A[i * d->nx + j] * d->x[j];
                    d->xn[i] = s;
                }
                memcpy(d->x, d->xn, sizeof(double) * d->nx);
                dist = t >= d->d_start - 1e-12 ? d->disturbance : 0.0;
                u = uc + dist;
            }
        } else if (d->kind == K_HOST) {
            dist = t >= d->d_start - 1e-12 ? d->disturbance : 0.0;
            u = d->u_cmd + dist;
        } else {
            u = waveform(d, t);
        }
        if (!d->armed)
            u = dist = 0.0;
    }
    /* 5. clamp, 6. apply */
    if (fabs(u) > d->u_limit) {
        u = u > 0 ? d->u_limit : -d->u_limit;
        clamped = 1;
    }
    uf = (float)u;
    cur = d->plant.apply(d->plant.ctx, uf);
    /* 7. the sample */
    flags = (uint8_t)((d->armed ? FL_ARMED : 0) | (d->fault ? FL_ESTOP : 0)
                      | (d->watchdog_latched ? FL_WATCHDOG : 0) | (running ? FL_RUNNING : 0)
                      | (clamped ? FL_CLAMPED : 0) | (running && d->kind == K_HOST ? FL_HOST : 0)
                      | (d->plant.place ? FL_SIM : 0));
    rec.tick = d->tick;
    rec.t = d->time;
    rec.ref = d->ref;
    rec.phi = pc;
    rec.delta = dc;
    rec.u = uf;
    rec.i = cur;
    rec.d = (float)dist;
    rec.flags = flags;
    rec.fault = d->fault ? d->fault : (d->watchdog_latched ? PC_F_WATCHDOG : 0);
    pack_record(b, &rec, running ? (int32_t)d->k : -1);
    emit(d, PC_SAMPLE, b, SAMPLE_LEN, 1);
    d->time += period(d);
    d->tick++;
    if (running) {
        d->buffer[d->nbuf++] = rec;
        d->k++;
        if (end < 0 && d->k >= d->n_samples)
            end = 0;
        if (end >= 0)
            finish(d, (uint8_t)end, end_fault);
    }
}
