/*
 * msvctl processor-in-the-loop firmware for QEMU's mps2-an386 (Cortex-M4F).
 *
 * The controller runs here, the plant on the host (python/msvctl/target/pil.py): the host sends
 * the configuration once and then, every sample, the measurement and the reference; the
 * firmware runs msv_ctrl_step and sends back its output with the SysTick ticks and the
 * stack bytes the call took. Protocol: pil_proto.h. The controller object is this
 * program's (.bss), as in flight firmware; the library has no state of its own.
 *
 * Beside the controller, a navigator (msv_nav, .bss too): NAVSTEP runs msv_nav_step, then
 * msv_nav_ctrl_input and msv_ctrl_step on its estimate, in sequence from this loop (what
 * msv_navctl_step does, but each call's stack measured on its own: the pair's peak is the
 * larger of the two, not their sum).
 *
 * Measurement: SysTick counts the processor clock (25 MHz on mps2); under QEMU -icount
 * shift=0 one tick is 40 instructions, so a count is exact to one tick. The stack below
 * the caller's SP is painted with MSV_PIL_PAINT before each measured call; the lowest
 * word that changed gives the call's worst stack (its frames, its callees' frames and
 * libm's).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "msvctl/msvctl.h"
#include "pil_proto.h"
#include "semihost.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_MASK 0x00FFFFFFu

#define MSV_PIL_PAINT 0xC5A3E1F7u
/* iterations of the calibration loop (two instructions each) */
#define CALIB_LOOPS 25000u

extern uint32_t __stack_limit, __stack_top;

typedef struct measure {
    uint32_t status, ticks, stack, zero;
} measure;

typedef struct hdr {
    uint32_t magic, version_type, seq, length;
} hdr;

/* every payload the host may send */
typedef union rx_payload {
    msv_ctrl_config cfg;
    struct {
        uint32_t flags, zero;
        msv_ctrl_input in;
    } step;
    uint32_t mask;
    msv_real thrust[MSV_MAX_THRUSTERS];
    msv_real tau[6];
    msv_nav_config nav_cfg;
    struct {
        uint32_t flags;
        float rejoin_limit; /* msv_nav_ctrl_input's, m (IEEE single) */
        msv_nav_meas meas;
        msv_real eta_r[6], eta_dot_r[6], eta_ddot_r[6];
    } navstep;
} rx_payload;

/* every reply, header first so that one write sends it */
typedef struct tx_record {
    hdr h;
    union {
        uint32_t hello[MSV_PIL_HELLO_WORDS + MSV_PIL_N_OFFSETS];
        struct {
            measure m;
            uint32_t value; /* INIT: sizeof(msv_ctrl); SET_FAULTS: lost DOF */
        } simple;
        struct {
            measure m, alloc;
            msv_ctrl_output out;
        } step;
        struct {
            measure m;
            msv_alloc_out out;
        } alloc;
        struct {
            measure m, nav, ctrl;
            uint32_t replays, replay_samples, k, zero;
            msv_ctrl_output out;
            msv_nav_out nav_out;
        } navstep;
        struct {
            uint32_t code;
            char text[120];
        } error;
    } p;
} tx_record;

static msv_ctrl ctrl;
static msv_nav nav;
static msv_ctrl_input nav_in; /* NAVSTEP: the controller's input (reference, then estimate) */
static rx_payload rx;
static tx_record tx;
static msv_alloc_out alloc_out;
static int32_t fd_in = -1, fd_out = -1;

static uint32_t sp_now(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

/* paints from the bottom of the stack region up to this (leaf) function's SP; volatile so
 * that the loop never becomes a memset call, whose own frame would be painted over */
static void __attribute__((noinline)) paint(void)
{
    volatile uint32_t *p = &__stack_limit;
    const uint32_t end = sp_now();
    while ((uint32_t)(uintptr_t)p < end) {
        *p++ = MSV_PIL_PAINT;
    }
}

/* bytes used below sp (the SP the measured call started from) since the last paint */
static uint32_t stack_used(uint32_t sp)
{
    const volatile uint32_t *p = &__stack_limit;
    if (*p != MSV_PIL_PAINT) {
        return MSV_PIL_STACK_OVERFLOW;
    }
    while ((uint32_t)(uintptr_t)p < sp && *p == MSV_PIL_PAINT) {
        ++p;
    }
    return sp - (uint32_t)(uintptr_t)p;
}

/* status, SysTick ticks and stack of one library call */
#define MEASURE(m, call)                                          \
    do {                                                          \
        uint32_t t0_, t1_, sp_;                                   \
        paint();                                                  \
        sp_ = sp_now();                                           \
        t0_ = SYST_CVR;                                           \
        (m).status = (uint32_t)(call);                            \
        t1_ = SYST_CVR;                                           \
        (m).ticks = (t0_ - t1_) & SYST_MASK;                      \
        (m).stack = stack_used(sp_);                              \
        (m).zero = 0u;                                            \
    } while (0)

static void systick_start(void)
{
    SYST_CSR = 0u;
    SYST_RVR = SYST_MASK;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* processor clock, no interrupt, enabled */
}

/* ticks for 2 CALIB_LOOPS instructions (subs + bne per iteration) */
static uint32_t calibrate(void)
{
    uint32_t n = CALIB_LOOPS, t0, t1;
    t0 = SYST_CVR;
    __asm__ volatile("1:\n\tsubs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    t1 = SYST_CVR;
    return (t0 - t1) & SYST_MASK;
}

static uint32_t fpscr(void)
{
#if defined(__ARM_FP) && __ARM_FP
    uint32_t v;
    __asm__ volatile("vmrs %0, fpscr" : "=r"(v));
    return v;
#else
    return 0xFFFFFFFFu;
#endif
}

static int send(uint32_t type, uint32_t seq, uint32_t length)
{
    tx.h.magic = MSV_PIL_MAGIC_TARGET;
    tx.h.version_type = MSV_PIL_VERSION | (type << 16);
    tx.h.seq = seq;
    tx.h.length = length;
    return sh_write(fd_out, &tx, sizeof(hdr) + length) == 0 ? 0 : -1;
}

/* sends an ERROR record (when the output is open) and prints the text; returns 1, the
 * program's exit code */
static int fail(uint32_t code, uint32_t seq, const char *text)
{
    size_t n = 0;
    memset(&tx.p.error, 0, sizeof tx.p.error);
    tx.p.error.code = code;
    while (text[n] != '\0' && n + 1 < sizeof tx.p.error.text) {
        tx.p.error.text[n] = text[n];
        ++n;
    }
    sh_write0("msvctl-pil: ");
    sh_write0(tx.p.error.text);
    sh_write0("\n");
    if (fd_out >= 0) {
        (void)send(MSV_PIL_ERROR, seq, (uint32_t)sizeof tx.p.error);
    }
    return 1;
}

/* reads exactly len bytes: 0, or 1 at end of input before any byte, -1 inside */
static int read_exact(void *buf, size_t len)
{
    size_t done = 0;
    while (done < len) {
        const int32_t left = sh_read(fd_in, (char *)buf + done, len - done);
        const size_t got = (len - done) - (size_t)left;
        if (left < 0 || got == 0u) {
            return done == 0u ? 1 : -1;
        }
        done += got;
    }
    return 0;
}

static void hello(uint32_t calib_ticks)
{
    uint32_t *w = tx.p.hello;
    unsigned k = MSV_PIL_HELLO_WORDS;
    w[0] = MSV_PIL_VERSION;
    w[1] = (uint32_t)sizeof(msv_real);
    w[2] = (uint32_t)MSV_MAX_THRUSTERS;
    w[3] = MSV_VERSION_MAJOR;
    w[4] = MSV_VERSION_MINOR;
    w[5] = MSV_VERSION_PATCH;
    w[6] = (uint32_t)sizeof(msv_ctrl);
    w[7] = (uint32_t)sizeof(msv_ctrl_config);
    w[8] = (uint32_t)sizeof(msv_ctrl_input);
    w[9] = (uint32_t)sizeof(msv_ctrl_output);
    w[10] = (uint32_t)sizeof(msv_alloc_out);
    w[11] = 2u * CALIB_LOOPS;
    w[12] = calib_ticks;
    w[13] = sp_now() - (uint32_t)(uintptr_t)&__stack_limit;
    w[14] = MSV_PIL_N_OFFSETS;
    w[15] = fpscr();
#define MSV_PIL_OFFSET_WORD(type, member) w[k++] = (uint32_t)offsetof(type, member);
    MSV_PIL_OFFSETS(MSV_PIL_OFFSET_WORD)
#undef MSV_PIL_OFFSET_WORD
}

static uint32_t expected_length(uint32_t type)
{
    switch (type) {
    case MSV_PIL_INIT: return (uint32_t)sizeof(msv_ctrl_config);
    case MSV_PIL_STEP: return (uint32_t)sizeof rx.step;
    case MSV_PIL_SET_FAULTS: return 4u;
    case MSV_PIL_REPORT_APPLIED: return (uint32_t)sizeof rx.thrust;
    case MSV_PIL_ALLOC: return (uint32_t)sizeof rx.tau;
    case MSV_PIL_NAV_INIT: return (uint32_t)sizeof(msv_nav_config);
    case MSV_PIL_NAVSTEP: return (uint32_t)sizeof rx.navstep;
    default: return 0u; /* SKIP, RESET, QUIT */
    }
}

/* NAVSTEP: the navigator, then the controller on its estimate (msv_navctl_step's sequence,
 * navctl.c), each call painted and timed on its own from the same SP */
static void navstep(uint32_t flags)
{
    msv_nav_out *const nout = &tx.p.navstep.nav_out;
    msv_ctrl_output *const out = &tx.p.navstep.out;
    uint32_t t0, t1, sp;
    msv_status st;
    memcpy(nav_in.eta_r, rx.navstep.eta_r, sizeof nav_in.eta_r);
    memcpy(nav_in.eta_dot_r, rx.navstep.eta_dot_r, sizeof nav_in.eta_dot_r);
    memcpy(nav_in.eta_ddot_r, rx.navstep.eta_ddot_r, sizeof nav_in.eta_ddot_r);
    paint();
    sp = sp_now();
    t0 = SYST_CVR;
    st = msv_nav_step(&nav, &rx.navstep.meas, nout);
    t1 = SYST_CVR;
    tx.p.navstep.nav.status = (uint32_t)st;
    tx.p.navstep.nav.ticks = (t0 - t1) & SYST_MASK;
    tx.p.navstep.nav.stack = stack_used(sp);
    if (!(flags & MSV_PIL_NAVSTEP_NAV_ONLY)) {
        paint();
        t0 = SYST_CVR;
        if (st == MSV_OK) {
            st = msv_nav_ctrl_input(nout, (msv_real)rx.navstep.rejoin_limit, &nav_in);
        }
        if (st == MSV_OK) {
            st = msv_ctrl_step(&ctrl, &nav_in, out);
        } else {
            (void)msv_ctrl_skip(&ctrl); /* the safe output over this sample: re-prime */
            memset(out, 0, sizeof *out);
            out->status = st;
        }
        t1 = SYST_CVR;
        tx.p.navstep.ctrl.status = (uint32_t)st;
        tx.p.navstep.ctrl.ticks = (t0 - t1) & SYST_MASK;
        tx.p.navstep.ctrl.stack = stack_used(sp);
    }
    tx.p.navstep.m.status = (uint32_t)st;
    tx.p.navstep.m.ticks = tx.p.navstep.nav.ticks + tx.p.navstep.ctrl.ticks;
    /* the larger of the two (MSV_PIL_STACK_OVERFLOW, the largest word, wins) */
    tx.p.navstep.m.stack = tx.p.navstep.nav.stack > tx.p.navstep.ctrl.stack
                               ? tx.p.navstep.nav.stack : tx.p.navstep.ctrl.stack;
    tx.p.navstep.replays = (uint32_t)nav.replays;
    tx.p.navstep.replay_samples = (uint32_t)nav.replay_samples;
    tx.p.navstep.k = (uint32_t)nav.k;
}

/* one request: runs it and sends the reply; 1 after QUIT, -1 when the reply failed */
static int serve(uint32_t type, uint32_t seq)
{
    uint32_t length = (uint32_t)sizeof(measure);
    memset(&tx.p, 0, sizeof tx.p);
    switch (type) {
    case MSV_PIL_INIT:
        MEASURE(tx.p.simple.m, msv_ctrl_init(&ctrl, &rx.cfg));
        tx.p.simple.value = (uint32_t)sizeof(msv_ctrl);
        length = (uint32_t)sizeof tx.p.simple;
        break;
    case MSV_PIL_STEP: {
        /* the allocator's inputs as the step will see them (it copies nothing else) */
        static msv_real prev[MSV_MAX_THRUSTERS];
        static msv_alloc_warm warm;
        const int reprime = ctrl.reprime;
        memcpy(prev, ctrl.thrust_prev, sizeof prev);
        warm = ctrl.alloc_warm;
        MEASURE(tx.p.step.m, msv_ctrl_step(&ctrl, &rx.step.in, &tx.p.step.out));
        if (rx.step.flags & MSV_PIL_STEP_TIME_ALLOC) {
            if (reprime) {
                memset(prev, 0, sizeof prev);
            }
            /* the call the step made, with its warm start (the last thrust and working
             * set; none after a re-prime) and its budget */
            MEASURE(tx.p.step.alloc,
                    msv_alloc_run_warm(&ctrl.alloc, tx.p.step.out.tau_cmd, prev, ctrl.ndob.h,
                                       reprime ? NULL : prev, ctrl.alloc_step_iter, &warm,
                                       &alloc_out));
        }
        length = (uint32_t)sizeof tx.p.step;
        break;
    }
    case MSV_PIL_SKIP:
        MEASURE(tx.p.simple.m, msv_ctrl_skip(&ctrl));
        break;
    case MSV_PIL_RESET:
        MEASURE(tx.p.simple.m, msv_ctrl_reset(&ctrl));
        break;
    case MSV_PIL_SET_FAULTS: {
        unsigned lost = 0u;
        MEASURE(tx.p.simple.m, msv_ctrl_set_faults(&ctrl, (unsigned)rx.mask, &lost));
        tx.p.simple.value = (uint32_t)lost;
        length = (uint32_t)sizeof tx.p.simple;
        break;
    }
    case MSV_PIL_REPORT_APPLIED:
        MEASURE(tx.p.simple.m, msv_ctrl_report_applied(&ctrl, rx.thrust));
        break;
    case MSV_PIL_ALLOC:
        MEASURE(tx.p.alloc.m, msv_alloc_run(&ctrl.alloc, rx.tau, &tx.p.alloc.out));
        length = (uint32_t)sizeof tx.p.alloc;
        break;
    case MSV_PIL_NAV_INIT:
        MEASURE(tx.p.simple.m, msv_nav_init(&nav, &rx.nav_cfg));
        tx.p.simple.value = (uint32_t)sizeof(msv_nav);
        length = (uint32_t)sizeof tx.p.simple;
        break;
    case MSV_PIL_NAVSTEP:
        navstep(rx.navstep.flags);
        length = (uint32_t)sizeof tx.p.navstep;
        break;
    default: /* MSV_PIL_QUIT */
        return send(type | MSV_PIL_REPLY, seq, length) == 0 ? 1 : -1;
    }
    return send(type | MSV_PIL_REPLY, seq, length) == 0 ? 0 : -1;
}

int main(void)
{
    uint32_t calib;
    systick_start();
    calib = calibrate();
    fd_in = sh_open(MSV_PIL_IN_NAME, SH_MODE_RB);
    if (fd_in < 0) {
        return fail(MSV_PIL_E_IO, 0u, "cannot open " MSV_PIL_IN_NAME " (semihosting enabled?)");
    }
    fd_out = sh_open(MSV_PIL_OUT_NAME, SH_MODE_WB);
    if (fd_out < 0) {
        return fail(MSV_PIL_E_IO, 0u, "cannot open " MSV_PIL_OUT_NAME);
    }
    hello(calib);
    if (send(MSV_PIL_HELLO, 0u, (uint32_t)sizeof tx.p.hello) != 0) {
        return fail(MSV_PIL_E_IO, 0u, "cannot write the HELLO record");
    }
    for (;;) {
        hdr h;
        uint32_t type, version;
        int r = read_exact(&h, sizeof h);
        if (r != 0) {
            return fail(MSV_PIL_E_IO, 0u, r > 0 ? "input closed before QUIT"
                                               : "input ended inside a record header");
        }
        if (h.magic != MSV_PIL_MAGIC_HOST) {
            return fail(MSV_PIL_E_MAGIC, h.seq, "bad magic word: not a msvctl PIL host "
                                                "record, or the stream is out of step");
        }
        version = h.version_type & 0xFFFFu;
        type = h.version_type >> 16;
        if (version != MSV_PIL_VERSION) {
            return fail(MSV_PIL_E_VERSION, h.seq, "protocol version differs from the "
                                                  "firmware's (rebuild the firmware)");
        }
        if (type < MSV_PIL_INIT || type > MSV_PIL_LAST) {
            return fail(MSV_PIL_E_TYPE, h.seq, "unknown request type");
        }
        if (h.length != expected_length(type)) {
            return fail(MSV_PIL_E_LENGTH, h.seq, "payload length differs from the firmware's "
                                                 "for this request (layout or thruster count)");
        }
        if (h.length > 0u && read_exact(&rx, h.length) != 0) {
            return fail(MSV_PIL_E_IO, h.seq, "input ended inside a record payload");
        }
        r = serve(type, h.seq);
        if (r < 0) {
            return fail(MSV_PIL_E_IO, h.seq, "cannot write a reply");
        }
        if (r > 0) {
            return 0;
        }
    }
}
