/*
 * msvctl PIL protocol: the records between the host (python/msvctl/target/pil.py) and the
 * firmware (pil_main.c). Version MSV_PIL_VERSION; python/msvctl/target/pil.py mirrors every
 * number here (tests/test_pil.py checks that they agree).
 *
 * Transport: two host FIFOs opened by the firmware through semihosting (SYS_OPEN,
 * SYS_READ, SYS_WRITE), MSV_PIL_IN_NAME (host -> target) and MSV_PIL_OUT_NAME
 * (target -> host), relative to QEMU's working directory. Binary, little-endian.
 *
 * Every record is a 16-byte header and a payload:
 *   uint32 magic    MSV_PIL_MAGIC_HOST (host -> target) or MSV_PIL_MAGIC_TARGET
 *   uint16 version  MSV_PIL_VERSION
 *   uint16 type     MSV_PIL_* below; a reply has the request's type | MSV_PIL_REPLY
 *   uint32 seq      the host's sequence number, echoed in the reply
 *   uint32 length   payload bytes (checked against the type's fixed size)
 *
 * The structs travel as their raw bytes in the target's layout (msv_real, the
 * firmware's MSV_MAX_THRUSTERS): msv_ctrl_config, msv_ctrl_input, msv_ctrl_output,
 * msv_alloc_out, msv_nav_config, msv_nav_meas, msv_nav_out. The HELLO record states
 * sizes and offsets (MSV_PIL_OFFSETS) so that the host can refuse a layout it does not
 * reproduce.
 *
 * Sequence: the firmware sends HELLO first; the host sends INIT, then any of STEP,
 * SKIP, RESET, SET_FAULTS, REPORT_APPLIED, ALLOC (before a successful INIT they get the
 * library's MSV_E_NOT_INIT); NAV_INIT configures the navigator beside the controller and
 * NAVSTEP runs both on one sample (before a successful NAV_INIT: MSV_E_NOT_INIT and the
 * safe output); QUIT ends the program (exit code 0).
 * A malformed record gets an ERROR record (uint32 code, then a NUL-terminated text) and
 * the firmware exits with code 1.
 *
 * Every reply payload starts with MEASURE, the measurement of the library call it ran
 * (four uint32, so that what follows is aligned for msv_real = double too):
 *   uint32 status   the msv_status returned
 *   uint32 ticks    SysTick ticks (processor clock) spent in the call
 *   uint32 stack    bytes of stack the call used (painting), from the caller's SP;
 *                   MSV_PIL_STACK_OVERFLOW when the painted region was used up
 *   uint32 0
 * Under QEMU -icount shift=0 an instruction takes 1 ns of virtual time and a tick
 * (25 MHz) is 40 instructions: HELLO carries a calibration (ticks for a loop of a known
 * instruction count) so that the host converts ticks to instructions.
 */
#ifndef MSV_PIL_PROTO_H
#define MSV_PIL_PROTO_H

#define MSV_PIL_MAGIC_HOST 0x4856534Du   /* "MSVH" in memory order */
#define MSV_PIL_MAGIC_TARGET 0x5456534Du /* "MSVT" */
#define MSV_PIL_VERSION 2u /* 2: NAV_INIT, NAVSTEP (the navigator beside the controller) */

#define MSV_PIL_IN_NAME "msvctl-pil.in"
#define MSV_PIL_OUT_NAME "msvctl-pil.out"

#define MSV_PIL_HEADER_BYTES 16u
#define MSV_PIL_REPLY 0x100u

/* requests (host -> target) and their payloads */
#define MSV_PIL_INIT 1u           /* msv_ctrl_config                  -> MEASURE, u32 sizeof(msv_ctrl) */
#define MSV_PIL_STEP 2u           /* u32 flags, u32 0, msv_ctrl_input -> MEASURE, MEASURE (alloc), msv_ctrl_output */
#define MSV_PIL_SKIP 3u           /* (none)                           -> MEASURE */
#define MSV_PIL_RESET 4u          /* (none)                           -> MEASURE */
#define MSV_PIL_SET_FAULTS 5u     /* u32 fault_mask                   -> MEASURE, u32 lost_dof */
#define MSV_PIL_REPORT_APPLIED 6u /* msv_real thrust[MSV_MAX_THRUSTERS] -> MEASURE */
#define MSV_PIL_ALLOC 7u          /* msv_real tau[6]                  -> MEASURE, msv_alloc_out */
#define MSV_PIL_QUIT 8u           /* (none)                           -> MEASURE (zeros), then exit 0 */
#define MSV_PIL_NAV_INIT 9u       /* msv_nav_config                   -> MEASURE, u32 sizeof(msv_nav) */
#define MSV_PIL_NAVSTEP 10u       /* u32 flags, f32 rejoin_limit, msv_nav_meas, msv_real eta_r[6],
                                   * eta_dot_r[6], eta_ddot_r[6]     -> MEASURE (pair),
                                   * MEASURE (navigator), MEASURE (controller), u32 replays,
                                   * u32 replay_samples, u32 k, u32 0 (the navigator's
                                   * counters after the step), msv_ctrl_output, msv_nav_out */
#define MSV_PIL_LAST 10u          /* the highest request type */
/* records the firmware sends on its own */
#define MSV_PIL_HELLO 0x1F0u
#define MSV_PIL_ERROR 0x1FFu

#define MSV_PIL_STACK_OVERFLOW 0xFFFFFFFFu

/* NAVSTEP: msv_nav_step, then msv_nav_ctrl_input and msv_ctrl_step (msv_ctrl_skip and the
 * safe output, status MSV_E_NAV or the navigator's error, when either fails): what
 * msv_navctl_step does, called in sequence from the firmware's loop so that the stack is
 * the larger of the two calls, not their sum. The stack is painted before each of the two
 * calls and the ticks are counted around each; the pair's MEASURE has the sum of the
 * ticks, the larger of the two stacks and the status msv_navctl_step would return. With
 * MSV_PIL_NAVSTEP_NAV_ONLY only msv_nav_step runs (a pre-roll: the navigator alone; the
 * controller's MEASURE and output are zeros, the pair's is the navigator's). */
#define MSV_PIL_NAVSTEP_NAV_ONLY 1u

/* STEP flags: also time msv_alloc_run_rate on the step's commanded wrench, alone, with
 * the controller's allocator and the previous thrust (the allocator's share of the step) */
#define MSV_PIL_STEP_TIME_ALLOC 1u

/* ERROR codes */
#define MSV_PIL_E_MAGIC 1u   /* a header without MSV_PIL_MAGIC_HOST */
#define MSV_PIL_E_VERSION 2u /* another protocol version */
#define MSV_PIL_E_TYPE 3u    /* unknown request type */
#define MSV_PIL_E_LENGTH 4u  /* payload length not the type's */
#define MSV_PIL_E_IO 5u      /* input ended inside a record, or before QUIT */

/* HELLO payload, uint32 words, in this order */
#define MSV_PIL_HELLO_WORDS 16u
/* version, sizeof(msv_real), MSV_MAX_THRUSTERS, library major, minor, patch,
 * sizeof(msv_ctrl), sizeof(msv_ctrl_config), sizeof(msv_ctrl_input), sizeof(msv_ctrl_output),
 * sizeof(msv_alloc_out), calibration instructions, calibration ticks, stack bytes
 * available for painting, MSV_PIL_N_OFFSETS, FPSCR at start (rounding mode, flush-to-zero
 * and default-NaN bits: all 0 is IEEE round-to-nearest with subnormals, as on the host),
 * then the MSV_PIL_N_OFFSETS offsets below. */
#define MSV_PIL_N_OFFSETS 17u
/* the offsets the host checks against its own layout of the same structs */
#define MSV_PIL_OFFSETS(X)                                 \
    X(msv_ctrl_config, vehicle)                            \
    X(msv_ctrl_config, vehicle.n_thrusters)                \
    X(msv_ctrl_config, vehicle.thrust_max)                 \
    X(msv_ctrl_config, dt)                                 \
    X(msv_ctrl_config, alloc_weight)                       \
    X(msv_ctrl_config, alloc_method)                       \
    X(msv_ctrl_config, velocity_filter_bandwidth)          \
    X(msv_ctrl_input, eta_ddot_r)                          \
    X(msv_ctrl_output, status)                             \
    X(msv_ctrl_output, nu_used)                            \
    X(msv_alloc_out, iterations)                           \
    X(msv_alloc_out, capped)                               \
    X(msv_nav_config, gate_reset)                          \
    X(msv_nav_config, invalid_std)                         \
    X(msv_nav_meas, fix)                                   \
    X(msv_nav_meas, accel)                                 \
    X(msv_nav_out, health)

#endif /* MSV_PIL_PROTO_H */
