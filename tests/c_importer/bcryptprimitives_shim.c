/*
 * TEST-ONLY stand-in for Windows' bcryptprimitives.dll, for running the win64 FMU under Wine 8.
 *
 * Rust's standard library (1.78 and later) seeds its hash maps through `ProcessPrng` from
 * bcryptprimitives.dll, which Windows 10 and later have and Wine 8 (Debian 12) lacks, so the
 * DLL would not load there. tests/python/test_windows.py builds this file with mingw and puts
 * the result beside the test importer (never into the FMU: a test asserts that) only when the
 * Wine prefix has no bcryptprimitives.dll of its own. It forwards to BCryptGenRandom, which
 * Wine has.
 */
#include <windows.h>
#include <bcrypt.h>
#include <stdlib.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x40000000u ? 0x40000000u : (ULONG)len;
        if (BCryptGenRandom(NULL, data, n, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) abort();
        data += n;
        len -= n;
    }
    return TRUE; /* ProcessPrng always succeeds (it is documented to) */
}
