/*
 * pc_frame.h -- frames of the PendCon rig's wire protocol (docs/rig-protocol.md, sections 2 and 3):
 * CRC-32, encoding, and a reader that resynchronises after damage. Portable C99, no heap, no OS.
 * The little-endian field helpers are static inline so the device module shares them.
 */
#ifndef PC_FRAME_H
#define PC_FRAME_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define PC_START_BYTE 0xA5
#define PC_MAX_PAYLOAD 4096
#define PC_FRAME_OVERHEAD 10
#define PC_RX_CAP (PC_MAX_PAYLOAD + PC_FRAME_OVERHEAD)

/* A frame reader that resynchronises after damage (protocol section 2.3). */
typedef struct {
    uint8_t buf[PC_RX_CAP];
    uint16_t n, consume;          /* bytes held; bytes of the frame last returned */
    uint32_t crc_errors, skipped;
} pc_reader;

typedef struct {
    uint8_t type;
    uint16_t seq;
    uint16_t len;
    const uint8_t *payload;
} pc_frame;

/* CRC-32 (IEEE 802.3 / zlib): pc_crc32(0, p, n); continues: pc_crc32(pc_crc32(0, a, na), b, nb). */
uint32_t pc_crc32(uint32_t crc, const uint8_t *p, size_t n);
void pc_reader_init(pc_reader *r);
void pc_reader_feed(pc_reader *r, const uint8_t *data, size_t n);
int pc_reader_next(pc_reader *r, pc_frame *f);   /* 1: a frame (valid until the next call) */
size_t pc_encode(uint8_t *out, uint8_t type, uint16_t seq, const uint8_t *payload, uint16_t len);
/* A NAK (type 0x83) answering cmd_seq: for a transport refusing a second host with code 12. */
size_t pc_encode_nak(uint8_t *out, uint16_t seq, uint16_t cmd_seq, uint8_t code, const char *msg);

/* ---------------------------------------------------------------- little-endian fields */
static inline uint16_t pc_rd16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t pc_rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline float pc_rdf32(const uint8_t *p) { uint32_t v = pc_rd32(p); float f; memcpy(&f, &v, 4); return f; }
static inline double pc_rdf64(const uint8_t *p)
{
    uint64_t v = (uint64_t)pc_rd32(p) | ((uint64_t)pc_rd32(p + 4) << 32);
    double x;
    memcpy(&x, &v, 8);
    return x;
}
static inline uint8_t *pc_wr16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); return p + 2; }
static inline uint8_t *pc_wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
    return p + 4;
}
static inline uint8_t *pc_wrf32(uint8_t *p, float f) { uint32_t v; memcpy(&v, &f, 4); return pc_wr32(p, v); }
static inline uint8_t *pc_wrf64(uint8_t *p, double x)
{
    uint64_t v;
    memcpy(&v, &x, 8);
    p = pc_wr32(p, (uint32_t)v);
    return pc_wr32(p, (uint32_t)(v >> 32));
}

#endif
