/* FNV-1a 64 over a whole serialized FMU state, header included: a bit flipped anywhere changes it. */
#include "checksum.h"

#include <stdint.h>
#include <string.h>

static uint64_t fnv1a64(const unsigned char *data, size_t size) {
    uint64_t hash = 14695981039346656037u;
    for (size_t i = 0; i < size; ++i) hash = (hash ^ data[i]) * 1099511628211u;
    return hash;
}

void seal_record(unsigned char *record, size_t size) {
    uint64_t hash = fnv1a64(record, size - CHECKSUM_SIZE);
    memcpy(record + size - CHECKSUM_SIZE, &hash, CHECKSUM_SIZE);
}

const char *record_damage(const unsigned char *record, size_t size, size_t minimum, const char *magic) {
    if (record == NULL || size < minimum + CHECKSUM_SIZE) return "it is too short";
    uint64_t stored;
    memcpy(&stored, record + size - CHECKSUM_SIZE, CHECKSUM_SIZE);
    if (stored == fnv1a64(record, size - CHECKSUM_SIZE)) return NULL;
    /* Which message fits: data that is no state of this kind at all, or a state with damage. */
    if (memcmp(record, magic, strlen(magic) + 1) != 0) return "it was not saved by a phantom-cosim FMU";
    return "it is damaged (checksum mismatch)";
}
