/* The checksum that seals a serialized FMU state, shared by the pythonfmu binary and the
 * Python-free FMUs (checksum.c). */
#ifndef PHANTOM_CHECKSUM_H
#define PHANTOM_CHECKSUM_H

#include <stddef.h>

/* A record ends with CHECKSUM_SIZE bytes: FNV-1a 64 of every byte before them (native byte order). */
enum { CHECKSUM_SIZE = 8 };

/* Writes the checksum of the `size`-byte record into its last CHECKSUM_SIZE bytes. */
void seal_record(unsigned char *record, size_t size);
/* Why the `size`-byte record (at least `minimum` bytes, beginning with the text `magic`) is
 * damaged, as a constant text, or NULL when its checksum holds. Check before reading anything of it. */
const char *record_damage(const unsigned char *record, size_t size, size_t minimum, const char *magic);

#endif
