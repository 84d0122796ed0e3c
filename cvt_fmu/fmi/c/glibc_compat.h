/*
 * Pins the glibc symbol versions of the native FMU's linux64 binary to the first x86-64 ones (GLIBC_2.2.5), so
 * that it loads on any x86-64 glibc, not only on the build machine's (exp, pow and log gained new versions in
 * glibc 2.29, memcpy in 2.14). cvt_fmu/csources.py passes it with -include to linux64 builds of the native FMU.
 */
#include <limits.h> /* defines __GLIBC__ on glibc */
#if defined(__linux__) && defined(__x86_64__) && defined(__GLIBC__)
__asm__(".symver exp,exp@GLIBC_2.2.5");
__asm__(".symver pow,pow@GLIBC_2.2.5");
__asm__(".symver log,log@GLIBC_2.2.5");
__asm__(".symver memcpy,memcpy@GLIBC_2.2.5");
#endif
