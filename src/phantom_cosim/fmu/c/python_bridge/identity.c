/* The one part of the binary that differs between FMUs: which slave it runs and its GUID.
 * Compiled for each FMU; every other file is compiled once per platform. */
#include "bridge.h"

#if !defined(SLAVE_MODULE) || !defined(SLAVE_CLASS) || !defined(FMU_GUID)
#error "compile with -DSLAVE_MODULE=... -DSLAVE_CLASS=... -DFMU_GUID=..."
#endif

const char slave_module[] = SLAVE_MODULE;
const char slave_class[] = SLAVE_CLASS;
const char block_model[] = SLAVE_CLASS;
const char fmu_guid[] = FMU_GUID;
