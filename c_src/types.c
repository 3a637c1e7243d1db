/* msvctl -- status strings and version. */
#include "msvctl/types.h"
#include "msv_internal.h"

#define MSV_STR2(x) #x
#define MSV_STR(x) MSV_STR2(x)

const char *msv_status_str(msv_status status)
{
    switch (status) {
    case MSV_OK: return "ok";
    case MSV_E_NULL: return "a required pointer argument is NULL";
    case MSV_E_NONFINITE: return "NaN or Inf in an input or parameter";
    case MSV_E_DIM: return "thruster count out of range (1 .. MSV_MAX_THRUSTERS)";
    case MSV_E_NOT_SPD: return "mass matrix is not symmetric positive definite";
    case MSV_E_RANK: return "thruster matrix is not of full row rank (some DOF cannot be actuated)";
    case MSV_E_DT: return "sample time out of range (ctrl.h: MSV_CTRL_DT_MIN .. _MAX)";
    case MSV_E_HORIZON: return "prediction horizon Tp out of range (ctrl.h: > 1.25 dt)";
    case MSV_E_BANDWIDTH: return "observer bandwidth out of range (ctrl.h: MSV_CTRL_POLE_DT_*)";
    case MSV_E_PARAM: return "a parameter is out of its valid range";
    case MSV_E_KIND: return "unknown controller kind";
    case MSV_E_GIMBAL: return "pitch at +-90 deg: Euler-angle kinematics J(eta) undefined";
    case MSV_E_NOT_INIT: return "object used before a successful init";
    case MSV_E_LIMITS: return "thrust limits invalid (need min <= 0 <= max, min < max)";
    case MSV_E_DIRECTION: return "thruster direction has (near) zero length";
    case MSV_E_PITCH:
        return "pitch beyond the controller's pitch_limit: attitude too close to +-90 deg";
    case MSV_E_NAV:
        return "navigation estimate not valid (no position, AHRS stale, or uncertainty beyond "
               "invalid_std): the safe output";
    case MSV_E_NO_THRUST: return "no healthy thruster: every thruster is marked failed";
    case MSV_E_POSITION:
        return "input position beyond MSV_CTRL_POSITION_MAX (ctrl.h): the safe output";
    case MSV_E_ANGLE: return "input angle beyond MSV_CTRL_ANGLE_MAX (ctrl.h): the safe output";
    case MSV_E_THRUST:
        return "reported thrust beyond the thruster's limits (ctrl.h: MSV_CTRL_REPORT_MARGIN)";
    case MSV_E_ABI:
        return "compiled against another layout of the library (thruster count, precision or "
               "version: MSV_CTRL_ABI)";
    case MSV_E_CORRUPT: return "object invariants broken (corrupted object): refused";
    case MSV_STATUS_COUNT:
    default: break; /* not a status: a value outside 0 .. MSV_STATUS_COUNT - 1 */
    }
    return "unknown status code";
}

const char *msv_version(void)
{
    return MSV_STR(MSV_VERSION_MAJOR) "." MSV_STR(MSV_VERSION_MINOR) "." MSV_STR(MSV_VERSION_PATCH);
}

int msv_real_is_float(void)
{
#ifdef MSV_USE_FLOAT
    return 1;
#else
    return 0;
#endif
}
