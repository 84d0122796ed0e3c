/*
 * The hash of the sources a binary was built from (cvt_fmu/csources.py digest, passed as CVT_BUILD_HASH), which
 * cvt_fmu.cache.library compares with the present sources to find a stale binary. Every binary links this file.
 */
#ifndef CVT_BUILD_HASH
#define CVT_BUILD_HASH "unknown" /* compiled by an importer from an FMU's sources/ */
#endif

#if defined(_WIN32)
__declspec(dllexport)
#else
__attribute__((visibility("default")))
#endif
const char *cvtfmu_build_hash(void);

const char *cvtfmu_build_hash(void) { return CVT_BUILD_HASH; }
