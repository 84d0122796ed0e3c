/* CVTB container reader (format: cvtb.h). */
#include "cvtb.h"

#include <stdio.h>
#include <string.h>

static const unsigned char MAGIC[8] = {'C', 'V', 'T', 'B', '\r', '\n', 0x1a, '\n'};

/* CRC-32 (reflected polynomial 0xEDB88320, as zlib), eight bytes at a time ("slicing by 8") */
uint32_t cvtb_crc32(const unsigned char *p, size_t n) {
    static uint32_t table[8][256];
    static int ready = 0;
    uint32_t c = 0xFFFFFFFFu;
    if (!ready) {  /* idempotent: concurrent first calls write the same values */
        uint32_t k, v;
        int b;
        for (k = 0; k < 256; k++) {
            v = k;
            for (b = 0; b < 8; b++) v = (v & 1u) ? 0xEDB88320u ^ (v >> 1) : v >> 1;
            table[0][k] = v;
        }
        for (k = 0; k < 256; k++)
            for (b = 1; b < 8; b++) table[b][k] = (table[b - 1][k] >> 8) ^ table[0][table[b - 1][k] & 0xFFu];
        ready = 1;
    }
    while (n >= 8) {
        uint32_t lo = c ^ ((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24);
        c = table[7][lo & 0xFFu] ^ table[6][(lo >> 8) & 0xFFu] ^ table[5][(lo >> 16) & 0xFFu] ^ table[4][lo >> 24]
            ^ table[3][p[4]] ^ table[2][p[5]] ^ table[1][p[6]] ^ table[0][p[7]];
        p += 8;
        n -= 8;
    }
    while (n--) c = table[0][(c ^ *p++) & 0xFFu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

static uint32_t u32_at(const unsigned char *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static uint64_t u64_at(const unsigned char *p) { uint64_t v; memcpy(&v, p, 8); return v; }

int cvtb_open(CvtbFile *f, const void *data, size_t size, int verify, char *msg, size_t len) {
    const unsigned char *p = (const unsigned char *)data;
    const uint32_t probe = 1u;
    unsigned n, i;
    memset(f, 0, sizeof(*f));
    if (*(const unsigned char *)&probe != 1u) { snprintf(msg, len, "CVTB files need a little-endian host"); return 1; }
    if (p == NULL || size < 32 || memcmp(p, MAGIC, 8) != 0) {
        snprintf(msg, len, "not a CVTB file (bad magic or shorter than its header)");
        return 1;
    }
    if (((uintptr_t)p & 7u) != 0) { snprintf(msg, len, "CVTB buffer is not 8-byte aligned"); return 1; }
    if (u32_at(p + 8) != CVTB_VERSION) {
        snprintf(msg, len, "CVTB format version %u, this reader knows version %u", u32_at(p + 8), CVTB_VERSION);
        return 1;
    }
    n = u32_at(p + 12);
    if (u64_at(p + 16) != (uint64_t)size) {
        snprintf(msg, len, "CVTB file is %lu bytes, its header says %lu (truncated or padded)", (unsigned long)size,
                 (unsigned long)u64_at(p + 16));
        return 1;
    }
    if (n > 100000u || 32u + 64u * (uint64_t)n > (uint64_t)size) {
        snprintf(msg, len, "CVTB block table (%u entries) does not fit in the file", n);
        return 1;
    }
    if (verify && cvtb_crc32(p + 32, size - 32) != u32_at(p + 24)) {
        snprintf(msg, len, "CVTB checksum mismatch: the file is corrupted");
        return 1;
    }
    for (i = 0; i < n; i++) {
        const unsigned char *e = p + 32 + 64 * (size_t)i;
        uint32_t type = u32_at(e + 40);
        uint64_t off = u64_at(e + 48), count = u64_at(e + 56), width = type == CVTB_FLOAT64 ? 8 : type == CVTB_INT32 ? 4 : 1;
        if (memchr(e, 0, 40) == NULL || type < 1 || type > 3 || (off & 7u) != 0 || off > size
            || count > (size - off) / width) {
            snprintf(msg, len, "CVTB block %u is malformed (name, type or extent)", i);
            return 1;
        }
    }
    f->data = p;
    f->size = size;
    f->nblocks = n;
    return 0;
}

const void *cvtb_find(const CvtbFile *f, const char *name, unsigned type, size_t *count) {
    unsigned i;
    for (i = 0; i < f->nblocks; i++) {
        const unsigned char *e = f->data + 32 + 64 * (size_t)i;
        if (strcmp((const char *)e, name) == 0 && u32_at(e + 40) == type) {
            *count = (size_t)u64_at(e + 56);
            return f->data + u64_at(e + 48);
        }
    }
    *count = 0;
    return NULL;
}
