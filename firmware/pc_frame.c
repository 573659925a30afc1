/*
 * pc_frame.c -- frames of the PendCon rig's wire protocol (see pc_frame.h).
 */
#include "pc_frame.h"

/* ---------------------------------------------------------------- CRC-32 (IEEE 802.3 / zlib) */
static const uint32_t CRC_NIBBLE[16] = {
    0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u,
    0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu, 0x9B64C2B0u, 0x86D3D2D4u,
    0xA00AE278u, 0xBDBDF21Cu};

uint32_t pc_crc32(uint32_t crc, const uint8_t *p, size_t n)
{
    crc = ~crc;
    while (n--) {
        crc ^= *p++;
        crc = (crc >> 4) ^ CRC_NIBBLE[crc & 15u];
        crc = (crc >> 4) ^ CRC_NIBBLE[crc & 15u];
    }
    return ~crc;
}

/* ---------------------------------------------------------------- frames */
size_t pc_encode(uint8_t *out, uint8_t type, uint16_t seq, const uint8_t *payload, uint16_t len)
{
    out[0] = PC_START_BYTE;
    pc_wr16(out + 1, len);
    pc_wr16(out + 3, seq);
    out[5] = type;
    if (len)
        memcpy(out + 6, payload, len);
    pc_wr32(out + 6 + len, pc_crc32(0, out + 1, (size_t)5 + len));
    return (size_t)len + PC_FRAME_OVERHEAD;
}

size_t pc_encode_nak(uint8_t *out, uint16_t seq, uint16_t cmd_seq, uint8_t code, const char *msg)
{
    uint8_t body[3 + 120];
    size_t m = strlen(msg);
    if (m > 120)
        m = 120;
    pc_wr16(body, cmd_seq);
    body[2] = code;
    memcpy(body + 3, msg, m);
    return pc_encode(out, 0x83, seq, body, (uint16_t)(3 + m));   /* NAK */
}

void pc_reader_init(pc_reader *r) { memset(r, 0, sizeof *r); }

static void drop(pc_reader *r, uint16_t k)
{
    if (k >= r->n) {
        r->n = 0;
        return;
    }
    memmove(r->buf, r->buf + k, (size_t)(r->n - k));
    r->n = (uint16_t)(r->n - k);
}

void pc_reader_feed(pc_reader *r, const uint8_t *data, size_t n)
{
    if (r->consume) {
        drop(r, r->consume);
        r->consume = 0;
    }
    while (n) {
        size_t room = (size_t)PC_RX_CAP - r->n, m;
        if (!room) {                 /* full without a frame: the oldest byte cannot start one */
            drop(r, 1);
            r->skipped++;
            continue;
        }
        m = n < room ? n : room;
        memcpy(r->buf + r->n, data, m);
        r->n = (uint16_t)(r->n + m);
        data += m;
        n -= m;
    }
}

/* A complete frame with a valid CRC starting after offset 0: its offset, else 0. */
static uint16_t later_frame(const pc_reader *r)
{
    uint16_t j;
    for (j = 1; j + PC_FRAME_OVERHEAD <= r->n; j++) {
        uint16_t len;
        if (r->buf[j] != PC_START_BYTE)
            continue;
        len = pc_rd16(r->buf + j + 1);
        if (len > PC_MAX_PAYLOAD || (uint32_t)j + len + PC_FRAME_OVERHEAD > r->n)
            continue;
        if (pc_rd32(r->buf + j + 6 + len) == pc_crc32(0, r->buf + j + 1, (size_t)5 + len))
            return j;
    }
    return 0;
}

int pc_reader_next(pc_reader *r, pc_frame *f)
{
    if (r->consume) {
        drop(r, r->consume);
        r->consume = 0;
    }
    for (;;) {
        uint16_t i = 0, len, j;
        while (i < r->n && r->buf[i] != PC_START_BYTE)
            i++;
        if (i) {
            r->skipped += i;
            drop(r, i);
        }
        if (r->n < 6)
            return 0;
        len = pc_rd16(r->buf + 1);
        if (len > PC_MAX_PAYLOAD) {         /* not a start byte */
            r->skipped++;
            drop(r, 1);
            continue;
        }
        if ((uint32_t)len + PC_FRAME_OVERHEAD > r->n) {
            j = later_frame(r);              /* truncated if a valid frame follows (2.3) */
            if (!j)
                return 0;
            r->crc_errors++;
            r->skipped += j;
            drop(r, j);
            continue;
        }
        if (pc_rd32(r->buf + 6 + len) != pc_crc32(0, r->buf + 1, (size_t)5 + len)) {
            r->crc_errors++;                  /* drop only the start byte */
            r->skipped++;
            drop(r, 1);
            continue;
        }
        f->seq = pc_rd16(r->buf + 3);
        f->type = r->buf[5];
        f->len = len;
        f->payload = r->buf + 6;
        r->consume = (uint16_t)(len + PC_FRAME_OVERHEAD);
        return 1;
    }
}
