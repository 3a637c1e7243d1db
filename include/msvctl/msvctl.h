/* msvctl -- umbrella header: robust 6-DOF control (NDOB + explicit MPC) for underwater vehicles. */
#ifndef MSVCTL_MSVCTL_H
#define MSVCTL_MSVCTL_H

#include "msvctl/types.h"
#include "msvctl/model.h"
#include "msvctl/alloc.h"
#include "msvctl/ndob.h"
#include "msvctl/mpc.h"
#include "msvctl/ctrl.h"
#include "msvctl/plant.h"
#include "msvctl/nav.h"
#include "msvctl/navctl.h"

#endif /* MSVCTL_MSVCTL_H */
