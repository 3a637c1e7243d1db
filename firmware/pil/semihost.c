/* msvctl PIL firmware -- semihosting calls (see semihost.h). */
#include "semihost.h"

#define SYS_OPEN 0x01u
#define SYS_WRITE0 0x04u
#define SYS_WRITE 0x05u
#define SYS_READ 0x06u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static int32_t sh_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

static uint32_t cstrlen(const char *s)
{
    uint32_t n = 0u;
    while (s[n] != '\0') {
        ++n;
    }
    return n;
}

int32_t sh_open(const char *name, int32_t mode)
{
    uint32_t args[3];
    args[0] = (uint32_t)(uintptr_t)name;
    args[1] = (uint32_t)mode;
    args[2] = cstrlen(name);
    return sh_call(SYS_OPEN, args);
}

int32_t sh_read(int32_t handle, void *buf, size_t len)
{
    uint32_t args[3];
    args[0] = (uint32_t)handle;
    args[1] = (uint32_t)(uintptr_t)buf;
    args[2] = (uint32_t)len;
    return sh_call(SYS_READ, args);
}

int32_t sh_write(int32_t handle, const void *buf, size_t len)
{
    uint32_t args[3];
    args[0] = (uint32_t)handle;
    args[1] = (uint32_t)(uintptr_t)buf;
    args[2] = (uint32_t)len;
    return sh_call(SYS_WRITE, args);
}

void sh_write0(const char *text)
{
    (void)sh_call(SYS_WRITE0, text);
}

void sh_exit(uint32_t code)
{
    uint32_t args[2];
    args[0] = ADP_STOPPED_APPLICATION_EXIT;
    args[1] = code;
    (void)sh_call(SYS_EXIT_EXTENDED, args);
    for (;;) {
        /* not reached under QEMU; a debugger that ignores the call stops here */
    }
}
