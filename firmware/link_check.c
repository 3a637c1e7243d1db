/*
 * Bare-metal link check for Cortex-M: one controller and one step, linked against the
 * cross-built libmsvctl.a with newlib's nosys stubs. It proves that the library resolves
 * every symbol it needs on the target (libm in single precision) and shows its size.
 * The controller object lives in .bss of this program; the library itself has none.
 */
#include <string.h>

#include "msvctl/msvctl.h"

static msv_ctrl ctrl;
static msv_ctrl_config cfg;

int main(void)
{
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned i;
    memset(&in, 0, sizeof in);
    (void)msv_ctrl_config_default(&cfg);
    /* a cube-shaped unit vehicle with 6 thrusters on the axes: enough for init to pass */
    cfg.vehicle.mass = (msv_real)1;
    for (i = 0; i < 3; ++i) {
        cfg.vehicle.inertia_cg[i][i] = (msv_real)1;
    }
    cfg.vehicle.n_thrusters = 6u;
    for (i = 0; i < 6u; ++i) {
        cfg.vehicle.thruster_dir[i][i % 3u] = (msv_real)1;
        cfg.vehicle.thruster_pos[i][(i + 1u) % 3u] = (i < 3u) ? (msv_real)1 : (msv_real)-1;
    }
    if (msv_ctrl_init(&ctrl, &cfg) != MSV_OK) {
        return 1;
    }
    in.eta_r[0] = (msv_real)1;
    return msv_ctrl_step(&ctrl, &in, &out) == MSV_OK ? 0 : 2;
}
