/*
 * msvctl PIL firmware -- ARM semihosting (BKPT 0xAB on M-profile), the few calls the
 * PIL loop needs. QEMU executes them on the host with -semihosting-config
 * enable=on,target=native: files are the host's files, relative to QEMU's working
 * directory.
 */
#ifndef MSV_PIL_SEMIHOST_H
#define MSV_PIL_SEMIHOST_H

#include <stddef.h>
#include <stdint.h>

/* SYS_OPEN modes (ISO C fopen modes, semihosting numbering) */
#define SH_MODE_RB 1
#define SH_MODE_WB 5

/* handle >= 0, or -1 */
int32_t sh_open(const char *name, int32_t mode);
/* bytes NOT read (0: all read; len: end of file) */
int32_t sh_read(int32_t handle, void *buf, size_t len);
/* bytes NOT written (0: all written) */
int32_t sh_write(int32_t handle, const void *buf, size_t len);
/* writes a NUL-terminated text to the debugger's console (QEMU: its stdout) */
void sh_write0(const char *text);
/* ends the program with an exit code (SYS_EXIT_EXTENDED); QEMU exits with it */
void sh_exit(uint32_t code) __attribute__((noreturn));

#endif
