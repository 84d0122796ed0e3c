/*
 * CVTB: the binary container of the design tables and of an FMU's variable table (docs/formats.md).
 *
 * Little-endian, every number in it as the host stores it (the reader checks that the host is little-endian):
 *    0  char[8]  magic "CVTB\r\n\x1a\n"
 *    8  u32      format version (CVTB_VERSION)
 *   12  u32      number of blocks n
 *   16  u64      total size of the file [bytes]
 *   24  u32      CRC-32 (IEEE 802.3, as zlib.crc32) of bytes [32, size)
 *   28  u32      0
 *   32  n entries of 64 bytes: char name[40] (NUL-terminated), u32 type (1 float64, 2 int32, 3 bytes), u32 0,
 *       u64 offset of the data from the start of the file (a multiple of 8), u64 count (elements)
 *       then the data blocks.
 * cvt_fmu/container.py writes and reads the same layout.
 */
#ifndef CVTB_H
#define CVTB_H

#include <stddef.h>
#include <stdint.h>

#define CVTB_VERSION 1u
#define CVTB_FLOAT64 1u
#define CVTB_INT32 2u
#define CVTB_BYTES 3u

typedef struct {
    const unsigned char *data;
    size_t size;
    unsigned nblocks;
} CvtbFile;

uint32_t cvtb_crc32(const unsigned char *p, size_t n);

/* check the header and the entries of a buffer (8-byte aligned) and, with `verify`, its checksum (a pass over all of
   it: a caller that opens one buffer again, as the kernel does at every initialization, verifies it once); 0 on
   success, else a message */
int cvtb_open(CvtbFile *f, const void *data, size_t size, int verify, char *msg, size_t len);

/* the data of block `name` if it exists with this type (count set), else NULL */
const void *cvtb_find(const CvtbFile *f, const char *name, unsigned type, size_t *count);

#endif
