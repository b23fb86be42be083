#include "state_record.h"

#include <string.h>

#include "checksum.h"

#define STATE_MAGIC "phantom-cosim FMU state, v2"
enum { MAGIC_SIZE = 32, GUID_SIZE = 64 };

/* The build's GUID, which the block defines (block.h). */
extern const char fmu_guid[];

typedef struct {
    char magic[MAGIC_SIZE];
    char guid[GUID_SIZE];
    ShellFields shell;
    uint64_t size; /* of the whole record, checksum included */
} RecordHeader;

size_t record_size(size_t blob_size) { return sizeof(RecordHeader) + blob_size + CHECKSUM_SIZE; }

void record_write(unsigned char *record, const ShellFields *shell, const unsigned char *blob, size_t blob_size) {
    RecordHeader header;
    memset(&header, 0, sizeof header); /* the padding too: the same state, the same bytes */
    memcpy(header.magic, STATE_MAGIC, sizeof STATE_MAGIC);
    strncpy(header.guid, fmu_guid, GUID_SIZE - 1);
    header.shell.phase = shell->phase;
    header.shell.last_status = shell->last_status;
    header.shell.stop_time_defined = shell->stop_time_defined;
    header.shell.start_time = shell->start_time;
    header.shell.time = shell->time;
    header.shell.stop_time = shell->stop_time;
    header.size = record_size(blob_size);
    memcpy(record, &header, sizeof header);
    memcpy(record + sizeof header, blob, blob_size);
    seal_record(record, header.size);
}

const char *record_unusable(const unsigned char *record, size_t size, unsigned saved_phases) {
    if (record == NULL) return "it is NULL";
    const char *why = record_damage(record, size, sizeof(RecordHeader), STATE_MAGIC);
    if (why != NULL) return why;
    RecordHeader header;
    memcpy(&header, record, sizeof header);
    if (memcmp(header.magic, STATE_MAGIC, sizeof STATE_MAGIC) != 0) return "it was not saved by a phantom-cosim FMU";
    if (strncmp(header.guid, fmu_guid, GUID_SIZE) != 0) return "it was saved by another FMU (another GUID)";
    if (header.size != size) return "its size is not the size it records";
    unsigned phase = (unsigned)header.shell.phase;
    if (phase == 0 || (phase & (phase - 1)) != 0 || (phase & saved_phases) == 0)
        return "its phase is not one a state is saved in";
    return NULL;
}

size_t record_length(const unsigned char *record) {
    RecordHeader header;
    memcpy(&header, record, sizeof header);
    return (size_t)header.size;
}

void record_read(const unsigned char *record, ShellFields *shell, const unsigned char **blob, size_t *blob_size) {
    RecordHeader header;
    memcpy(&header, record, sizeof header);
    *shell = header.shell;
    *blob = record + sizeof header;
    *blob_size = (size_t)header.size - sizeof header - CHECKSUM_SIZE;
}

const char NOT_A_LIVE_STATE[] = "it is not a live state of this FMU instance (freed already, or never its own)";

const char *stored_state_unusable(StateStore *store, const void *state) {
    if (state == NULL) return "it is NULL";
    if (!registry_holds(&store->live, state)) return NOT_A_LIVE_STATE;
    return record_unusable(state, record_length(state), store->saved_phases);
}

unsigned char *stored_record(StateStore *store, void *state, size_t size) {
    if (state != NULL && registry_holds(&store->live, state) && record_length(state) == size) return state;
    free_stored_state(store, state);
    unsigned char *record = store->memory.allocate(store->memory.context, size, 1);
    if (record != NULL && registry_add(&store->live, record) != 0) {
        store->memory.release(store->memory.context, record);
        return NULL;
    }
    return record;
}

int free_stored_state(StateStore *store, void *state) {
    if (state == NULL || !registry_remove(&store->live, state)) return 0;
    store->memory.release(store->memory.context, state);
    return 1;
}

void clear_state_store(StateStore *store) {
    for (void *state = registry_take(&store->live); state != NULL; state = registry_take(&store->live))
        store->memory.release(store->memory.context, state);
    registry_clear(&store->live);
}

Status save_state(StateStore *store, Block *block, const ShellFields *shell, void **state, Reason *why) {
    unsigned char *blob;
    size_t blob_size;
    if (block_save(block, &blob, &blob_size, why) != STATUS_OK) return STATUS_ERROR;
    unsigned char *record = stored_record(store, *state, record_size(blob_size));
    if (record != NULL) record_write(record, shell, blob, blob_size);
    store->memory.release(store->memory.context, blob);
    if (record == NULL) return STATUS_ERROR; /* out of memory: no text */
    *state = record;
    return STATUS_OK;
}

Status restore_state(Block *block, const unsigned char *record, ShellFields *shell, Reason *why) {
    ShellFields saved;
    const unsigned char *blob;
    size_t blob_size;
    record_read(record, &saved, &blob, &blob_size);
    if (block_restore(block, blob, blob_size, why) != STATUS_OK) return STATUS_ERROR;
    *shell = saved;
    return STATUS_OK;
}
