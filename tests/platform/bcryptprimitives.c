/* Test-only stand-in for Windows' bcryptprimitives.dll, which Wine 8 lacks: ProcessPrng, the
 * one function the Rust standard library imports from it, filled by RtlGenRandom
 * (advapi32's SystemFunction036). Windows 10 and later ship the real DLL; it is never packed
 * into an FMU. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len)
{
    while (len > 0) {
        ULONG chunk = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
