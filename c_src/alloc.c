/* msvctl -- thruster effectiveness matrix and weighted pseudo-inverse allocation. */
#include <string.h>

#include "msvctl/alloc.h"
#include "msv_internal.h"

msv_status msv_thruster_matrix(const msv_vehicle *veh, msv_real B[6][MSV_MAX_THRUSTERS])
{
    unsigned i, j;
    if (veh == NULL || B == NULL) {
        return MSV_E_NULL;
    }
    if (veh->n_thrusters < 1u || veh->n_thrusters > (unsigned)MSV_MAX_THRUSTERS) {
        return MSV_E_DIM;
    }
    for (j = 0; j < 6; ++j) {
        for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
            B[j][i] = MSV_R(0);
        }
    }
    for (i = 0; i < veh->n_thrusters; ++i) {
        const msv_real *d = veh->thruster_dir[i];
        msv_real u[3], m[3], len;
        if (!msv_all_finite(d, 3) || !msv_all_finite(veh->thruster_pos[i], 3)) {
            return MSV_E_NONFINITE;
        }
        len = MSV_SQRT(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(len > MSV_R(1e-6))) {
            return MSV_E_DIRECTION;
        }
        for (j = 0; j < 3; ++j) {
            u[j] = d[j] / len;
        }
        msv_cross(veh->thruster_pos[i], u, m);
        for (j = 0; j < 3; ++j) {
            B[j][i] = u[j];
            B[3 + j][i] = m[j];
        }
    }
    return MSV_OK;
}

/*
 * Weighted minimum-norm pseudo-inverse over the thrusters in `use`:
 * pinv = W^-1 B' (B W^-1 B')^+, the pseudo-inverse of the 6x6 Gram matrix
 * from its eigen-decomposition so that rank loss gives least squares instead
 * of a division by zero. Returns the rank.
 */
static unsigned pinv_subset(const msv_real *B, const msv_real *weight,
                            unsigned n, unsigned use, msv_real pinv[MSV_MAX_THRUSTERS][6])
{
    msv_real A[6][6], V[6][6], w[6], Ap[6][6];
    msv_real wmax = MSV_R(0);
    unsigned i, j, k, rank = 0;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            msv_real s = MSV_R(0);
            for (k = 0; k < n; ++k) {
                if (use & (1u << k)) {
                    s += B[MSV_MAX_THRUSTERS * i + k] * B[MSV_MAX_THRUSTERS * j + k] / weight[k];
                }
            }
            A[i][j] = s;
        }
    }
    msv_sym6_eig(&A[0][0], w, V);
    for (i = 0; i < 6; ++i) {
        if (w[i] > wmax) {
            wmax = w[i];
        }
    }
    for (k = 0; k < 6; ++k) {
        if (wmax > MSV_R(0) && w[k] > MSV_RANK_RTOL * wmax) {
            ++rank;
            w[k] = MSV_R(1) / w[k];
        } else {
            w[k] = MSV_R(0);
        }
    }
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            msv_real s = MSV_R(0);
            for (k = 0; k < 6; ++k) {
                s += V[i][k] * w[k] * V[j][k];
            }
            Ap[i][j] = s;
        }
    }
    for (k = 0; k < MSV_MAX_THRUSTERS; ++k) {
        for (j = 0; j < 6; ++j) {
            msv_real s = MSV_R(0);
            if (k < n && (use & (1u << k))) {
                for (i = 0; i < 6; ++i) {
                    s += B[MSV_MAX_THRUSTERS * i + k] * Ap[i][j];
                }
                s /= weight[k];
            }
            pinv[k][j] = s;
        }
    }
    return rank;
}

static unsigned all_mask(unsigned n)
{
    return (n >= 32u) ? 0xFFFFFFFFu : ((1u << n) - 1u);
}

msv_status msv_alloc_init(msv_alloc *a, const msv_vehicle *veh, const msv_real *weights)
{
    msv_alloc tmp;
    msv_status st;
    unsigned i;
    if (a == NULL || veh == NULL) {
        return MSV_E_NULL;
    }
    memset(&tmp, 0, sizeof tmp); /* padding too: copies of the object compare bytewise */
    st = msv_thruster_matrix(veh, tmp.B);
    if (st != MSV_OK) {
        return st;
    }
    tmp.n = veh->n_thrusters;
    tmp.use_limits = veh->use_limits ? 1 : 0;
    for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
        msv_real wi = MSV_R(1);
        if (weights != NULL && i < tmp.n) {
            wi = weights[i];
            if (!MSV_ISFINITE(wi)) {
                return MSV_E_NONFINITE;
            }
            if (!(wi > MSV_R(0))) {
                return MSV_E_PARAM;
            }
        }
        tmp.weight[i] = wi;
        tmp.t_min[i] = (i < tmp.n) ? veh->thrust_min[i] : MSV_R(0);
        tmp.t_max[i] = (i < tmp.n) ? veh->thrust_max[i] : MSV_R(0);
        if (tmp.use_limits && i < tmp.n) {
            if (!MSV_ISFINITE(tmp.t_min[i]) || !MSV_ISFINITE(tmp.t_max[i])) {
                return MSV_E_NONFINITE;
            }
            if (tmp.t_min[i] > MSV_R(0) || tmp.t_max[i] < MSV_R(0) ||
                !(tmp.t_min[i] < tmp.t_max[i])) {
                return MSV_E_LIMITS;
            }
        }
    }
    tmp.fault_mask = 0u;
    tmp.rank = pinv_subset(&tmp.B[0][0], tmp.weight, tmp.n, all_mask(tmp.n), tmp.pinv);
    if (tmp.rank < 6u) {
        return MSV_E_RANK;
    }
    tmp.initialised = 1;
    *a = tmp;
    return MSV_OK;
}

msv_status msv_alloc_set_faults(msv_alloc *a, unsigned fault_mask, unsigned *lost_dof)
{
    if (a == NULL) {
        return MSV_E_NULL;
    }
    if (!a->initialised) {
        return MSV_E_NOT_INIT;
    }
    if ((fault_mask & ~all_mask(a->n)) != 0u) {
        return MSV_E_DIM;
    }
    a->fault_mask = fault_mask;
    a->rank = pinv_subset(&a->B[0][0], a->weight, a->n, all_mask(a->n) & ~fault_mask, a->pinv);
    if (lost_dof != NULL) {
        *lost_dof = 6u - a->rank;
    }
    return MSV_OK;
}

static void apply_pinv(const msv_real *pinv, unsigned n, const msv_real tau[6],
                       msv_real *T)
{
    unsigned i, j;
    for (i = 0; i < n; ++i) {
        msv_real s = MSV_R(0);
        for (j = 0; j < 6; ++j) {
            s += pinv[6u * i + j] * tau[j];
        }
        T[i] = s;
    }
}

msv_status msv_alloc_run(const msv_alloc *a, const msv_real tau[6], msv_alloc_out *out)
{
    msv_real T[MSV_MAX_THRUSTERS], pinv[MSV_MAX_THRUSTERS][6], rem[6], fixed_tau[6];
    msv_real tnorm = MSV_R(0);
    unsigned healthy, fixed = 0u, i, j, pass;
    if (a == NULL || tau == NULL || out == NULL) {
        return MSV_E_NULL;
    }
    msv_zero(out->thrust, MSV_MAX_THRUSTERS);
    msv_zero(out->tau_achieved, 6);
    out->sat_mask = 0u;
    out->axis_limited = 0u;
    if (!a->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(tau, 6)) {
        return MSV_E_NONFINITE;
    }
    healthy = all_mask(a->n) & ~a->fault_mask;
    msv_zero(T, MSV_MAX_THRUSTERS);
    for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
        for (j = 0; j < 6; ++j) {
            pinv[i][j] = a->pinv[i][j];
        }
    }
    apply_pinv(&pinv[0][0], a->n, tau, T);
    if (a->use_limits) {
        /* Redistributed pseudo-inverse: fix violators at their limit and spread the
         * remaining wrench over the free thrusters; each pass fixes at least one. */
        for (pass = 0; pass < a->n; ++pass) {
            unsigned viol = 0u;
            for (i = 0; i < a->n; ++i) {
                if ((healthy & ~fixed & (1u << i)) &&
                    (T[i] > a->t_max[i] || T[i] < a->t_min[i])) {
                    viol |= 1u << i;
                    T[i] = (T[i] > a->t_max[i]) ? a->t_max[i] : a->t_min[i];
                }
            }
            if (viol == 0u) {
                break;
            }
            fixed |= viol;
            if ((healthy & ~fixed) == 0u) {
                break;
            }
            for (i = 0; i < a->n; ++i) {
                if (!(fixed & (1u << i))) {
                    T[i] = MSV_R(0);
                }
            }
            msv_matB_vec(&a->B[0][0], a->n, T, fixed_tau);
            for (j = 0; j < 6; ++j) {
                rem[j] = tau[j] - fixed_tau[j];
            }
            (void)pinv_subset(&a->B[0][0], a->weight, a->n, healthy & ~fixed, pinv);
            {
                msv_real Tf[MSV_MAX_THRUSTERS];
                apply_pinv(&pinv[0][0], a->n, rem, Tf);
                for (i = 0; i < a->n; ++i) {
                    if ((healthy & ~fixed) & (1u << i)) {
                        T[i] = Tf[i];
                    }
                }
            }
        }
        /* a last clip in case the pass budget ran out */
        for (i = 0; i < a->n; ++i) {
            if (T[i] > a->t_max[i]) {
                T[i] = a->t_max[i];
                fixed |= 1u << i;
            } else if (T[i] < a->t_min[i]) {
                T[i] = a->t_min[i];
                fixed |= 1u << i;
            }
        }
        /* saturated = asked for more than its limit (a thruster merely resting at a
         * limit of 0 is not) */
        out->sat_mask = fixed & healthy;
    }
    for (i = 0; i < a->n; ++i) {
        if (!(healthy & (1u << i))) {
            T[i] = MSV_R(0);
        }
    }
    if (!msv_all_finite(T, a->n)) {
        msv_zero(out->thrust, MSV_MAX_THRUSTERS);
        out->sat_mask = 0u;
        return MSV_E_NONFINITE;
    }
    msv_matB_vec(&a->B[0][0], a->n, T, out->tau_achieved);
    if (!msv_all_finite(out->tau_achieved, 6)) {
        /* finite thrusts whose wrench overflows (huge lever arms): no usable output */
        msv_zero(out->tau_achieved, 6);
        out->sat_mask = 0u;
        return MSV_E_NONFINITE;
    }
    msv_copy(out->thrust, T, a->n);
    for (j = 0; j < 6; ++j) {
        if (MSV_FABS(tau[j]) > tnorm) {
            tnorm = MSV_FABS(tau[j]);
        }
    }
    for (j = 0; j < 6; ++j) {
        if (MSV_FABS(out->tau_achieved[j] - tau[j]) >
            MSV_SQRT(MSV_EPS) * (tnorm + MSV_R(1))) {
            out->axis_limited |= 1u << j;
        }
    }
    return MSV_OK;
}

msv_status msv_alloc_wrench(const msv_alloc *a, const msv_real *thrust, msv_real tau[6])
{
    if (a == NULL || thrust == NULL || tau == NULL) {
        return MSV_E_NULL;
    }
    if (!a->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(thrust, a->n)) {
        return MSV_E_NONFINITE;
    }
    msv_matB_vec(&a->B[0][0], a->n, thrust, tau);
    return msv_all_finite(tau, 6) ? MSV_OK : MSV_E_NONFINITE;
}
