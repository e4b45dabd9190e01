/* A stand-in for Windows' bcryptprimitives.dll, which Wine 8 lacks and the Rust standard
 * library's random seed (ProcessPrng) needs. Only for running the Windows build under Wine in
 * CI: on Windows the system's DLL is used. */
#include <windows.h>
BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);
__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    return SystemFunction036(data, (ULONG)len);
}
