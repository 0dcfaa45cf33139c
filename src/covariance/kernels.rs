//! The steppers' allocation-free combinations of products (explicit part, congruence), on
//! owned `Mat` workspaces; the product, the symmetric load and the checked store are the
//! small-kernel layer's ([`crate::linalg::small`]).

pub(crate) use crate::linalg::small::{
    load_symmetric, product, store_checked_mat as store_checked,
};
use faer::{Mat, MatRef};

/// `out = K + alpha (A K + K Aᵀ) + c0 Q0 + c1 Q1`, symmetric by construction; `tmp` receives
/// `A K`. `k`, `q0`, `q1` are symmetric (only their lower triangles are read).
#[allow(clippy::too_many_arguments)]
pub(crate) fn explicit_part(
    out: &mut Mat<f64>,
    tmp: &mut Mat<f64>,
    a: &Mat<f64>,
    k: &Mat<f64>,
    alpha: f64,
    q0: &Mat<f64>,
    c0: f64,
    q1: &Mat<f64>,
    c1: f64,
) {
    let n = a.nrows();
    if alpha != 0.0 {
        product(tmp, a, k, false);
    }
    for j in 0..n {
        for i in j..n {
            let lyap = if alpha != 0.0 {
                alpha * (tmp[(i, j)] + tmp[(j, i)])
            } else {
                0.0
            };
            let v = k[(i, j)] + lyap + c0 * q0[(i, j)] + c1 * q1[(i, j)];
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
}

/// `out = Φ K Φᵀ + Qd`, symmetric by construction; `tmp` receives `Φ K`.
pub(crate) fn congruence_plus(
    out: &mut Mat<f64>,
    tmp: &mut Mat<f64>,
    phi: MatRef<'_, f64>,
    phi_owned: &mut Mat<f64>,
    k: &Mat<f64>,
    qd: MatRef<'_, f64>,
) {
    let n = k.nrows();
    phi_owned.copy_from(phi);
    product(tmp, phi_owned, k, false);
    product(out, tmp, phi_owned, true);
    for j in 0..n {
        for i in j..n {
            let v = 0.5 * (out[(i, j)] + out[(j, i)]) + 0.5 * (qd[(i, j)] + qd[(j, i)]);
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
}
