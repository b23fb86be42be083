/* An FMU state as both shells keep and serialize it (state_record.c): a header with the shell's
 * own fields, then the block's blob, then the checksum of all that (checksum.h). A saved state is
 * that record in memory, and serializing it copies its bytes (native byte order: a serialized
 * state is for the platform that wrote it). */
#ifndef PHANTOM_STATE_RECORD_H
#define PHANTOM_STATE_RECORD_H

#include <stddef.h>
#include <stdint.h>

#include "block.h"
#include "registry.h"

/* What the shell saves of itself. */
typedef struct {
    int32_t phase;       /* the shell's state, in its own numbering */
    int32_t last_status; /* what the last doStep returned */
    int32_t stop_time_defined;
    double start_time, time, stop_time;
} ShellFields;

/* The size of the record holding a blob of `blob_size` bytes. */
size_t record_size(size_t blob_size);
/* Writes and seals the record (record_size(blob_size) bytes at `record`). */
void record_write(unsigned char *record, const ShellFields *shell, const unsigned char *blob, size_t blob_size);
/* Why the `size`-byte record cannot be used by this FMU, as a constant text, or NULL: its checksum
 * is checked before anything else of it is read, then whose it is, its sizes and its phase (one
 * of the bits of `saved_phases`, the shell's states a state is saved in). */
const char *record_unusable(const unsigned char *record, size_t size, unsigned saved_phases);
/* The size a record of this FMU says it has (read only from a live state of its own). */
size_t record_length(const unsigned char *record);
/* The shell's fields and the blob of a usable record. */
void record_read(const unsigned char *record, ShellFields *shell, const unsigned char **blob, size_t *blob_size);

/* The FMU states of one instance: records in the host's memory, registered as live until freed. */
typedef struct {
    Registry live;
    BlockHost memory; /* its allocate, release and context */
    unsigned saved_phases;
} StateStore;

/* Why the pointer `state` a host holds cannot be used, or NULL: it is read only when it is one
 * of the store's live states, and then checked whole. */
const char *stored_state_unusable(StateStore *store, const void *state);
/* A record of `size` bytes for a state: `state` itself when it is a live state of this size, else
 * a new one registered as live (a live `state` freed); NULL when memory is exhausted. */
unsigned char *stored_record(StateStore *store, void *state, size_t size);
/* Frees a live state; 0 (nothing read) when it is not one. */
int free_stored_state(StateStore *store, void *state);
/* Frees every state left, and the store's own memory. */
void clear_state_store(StateStore *store);

/* The block's state with the shell's fields into a record for *state (stored_record), or why not. */
Status save_state(StateStore *store, Block *block, const ShellFields *shell, void **state, Reason *why);
/* The block put back in the state of a usable record, and the shell's fields of it, or why not. */
Status restore_state(Block *block, const unsigned char *record, ShellFields *shell, Reason *why);

/* What stored_state_unusable says of a pointer that is not a live state. */
extern const char NOT_A_LIVE_STATE[];

#endif
