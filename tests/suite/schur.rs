//! Real Schur decomposition: orthogonality, reconstruction, structure of `T`, eigenvalues
//! against faer's independent eigenvalue solver, errors.

use randvib::Error;
use randvib::faer::linalg::solvers::DenseSolveCore;
use randvib::faer::{Mat, MatRef};
use randvib::linalg::RealSchur;

use crate::common;

use common::{SplitMix as SplitMix64, fro};

/// Checks every property of a decomposition of `a`; returns (orthogonality, reconstruction).
fn check_decomposition(a: MatRef<'_, f64>, schur: &RealSchur) -> (f64, f64) {
    let n = a.nrows();
    let (t, q) = (schur.t(), schur.q());
    let eye = Mat::<f64>::identity(n, n);
    let orth = fro((q.transpose() * q - &eye).as_ref()) / (n.max(1) as f64).sqrt();
    let recon = fro((q * t * q.transpose() - a).as_ref()) / fro(a).max(f64::MIN_POSITIVE);
    // Quasi-triangular with standardized blocks.
    for j in 0..n {
        for i in (j + 2)..n {
            assert_eq!(t[(i, j)], 0.0, "T({i},{j}) below the subdiagonal");
        }
    }
    let (re, im) = schur.eigenvalues();
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            assert!(
                i + 2 >= n || t[(i + 2, i + 1)] == 0.0,
                "two consecutive subdiagonal entries at {i}"
            );
            assert_eq!(
                t[(i, i)],
                t[(i + 1, i + 1)],
                "2×2 block at {i} not standardized"
            );
            assert!(
                t[(i, i + 1)] * t[(i + 1, i)] < 0.0,
                "2×2 block at {i} has real eigenvalues"
            );
            let beta = (t[(i, i + 1)].abs()).sqrt() * (t[(i + 1, i)].abs()).sqrt();
            assert_eq!(re[i], t[(i, i)]);
            assert_eq!(re[i + 1], t[(i, i)]);
            assert!((im[i] - beta).abs() <= 1e-14 * beta && im[i] > 0.0);
            assert_eq!(im[i + 1], -im[i]);
            i += 2;
        } else {
            assert_eq!(re[i], t[(i, i)]);
            assert_eq!(im[i], 0.0);
            i += 1;
        }
    }
    (orth, recon)
}

/// Compares the eigenvalues with faer's (sorted), to `tol` relative to ‖A‖.
fn check_eigenvalues(a: MatRef<'_, f64>, schur: &RealSchur, tol: f64) {
    let n = a.nrows();
    if n == 0 {
        return;
    }
    let reference = a.eigenvalues().expect("faer eigenvalues");
    let mut theirs: Vec<(f64, f64)> = reference.iter().map(|z| (z.re, z.im)).collect();
    let (re, im) = schur.eigenvalues();
    let mut ours: Vec<(f64, f64)> = (0..n).map(|i| (re[i], im[i])).collect();
    let key = |x: &(f64, f64), y: &(f64, f64)| {
        x.0.partial_cmp(&y.0)
            .unwrap()
            .then(x.1.partial_cmp(&y.1).unwrap())
    };
    ours.sort_by(key);
    theirs.sort_by(key);
    let scale = fro(a);
    // Match greedily (sorting can interleave nearly equal real parts).
    let mut used = vec![false; n];
    for o in &ours {
        let (mut best, mut arg) = (f64::INFINITY, 0);
        for (k, th) in theirs.iter().enumerate() {
            let d = (o.0 - th.0).hypot(o.1 - th.1);
            if !used[k] && d < best {
                best = d;
                arg = k;
            }
        }
        used[arg] = true;
        assert!(
            best <= tol * scale,
            "eigenvalue {o:?} off by {best:e} (n = {n})"
        );
    }
}

#[test]
fn random_matrices_all_sizes() {
    let mut rng = SplitMix64(1);
    let sizes: Vec<usize> = (0..=20).chain([31, 50, 77, 120, 200]).collect();
    for &n in &sizes {
        let a = rng.matrix(n, n);
        let mut schur = RealSchur::new(n);
        schur.compute(a.as_ref()).unwrap();
        let (orth, recon) = check_decomposition(a.as_ref(), &schur);
        assert!(orth <= 1e-13, "n = {n}: ‖QᵀQ − I‖ = {orth:e}");
        assert!(recon <= 1e-13, "n = {n}: ‖QTQᵀ − A‖/‖A‖ = {recon:e}");
        check_eigenvalues(a.as_ref(), &schur, 1e-9);
    }
}

#[test]
fn complex_pairs_and_known_spectrum() {
    // Block-diagonal with known eigenvalues -0.1 ± 5i, -2 ± 0.5i, -3, hidden by an orthogonal-ish
    // similarity (a random well-conditioned one).
    let n = 5;
    let mut d = Mat::<f64>::zeros(n, n);
    d[(0, 0)] = -0.1;
    d[(0, 1)] = 5.0;
    d[(1, 0)] = -5.0;
    d[(1, 1)] = -0.1;
    d[(2, 2)] = -2.0;
    d[(2, 3)] = 1.0;
    d[(3, 2)] = -0.25;
    d[(3, 3)] = -2.0;
    d[(4, 4)] = -3.0;
    let mut rng = SplitMix64(7);
    let mut s = rng.matrix(n, n);
    for i in 0..n {
        s[(i, i)] += 4.0;
    }
    let sinv = s.partial_piv_lu().inverse();
    let a = &s * &d * &sinv;
    let mut schur = RealSchur::new(n);
    schur.compute(a.as_ref()).unwrap();
    let (orth, recon) = check_decomposition(a.as_ref(), &schur);
    assert!(orth <= 1e-13 && recon <= 1e-13);
    let (re, im) = schur.eigenvalues();
    let mut got: Vec<(f64, f64)> = (0..n).map(|i| (re[i], im[i])).collect();
    got.sort_by(|x, y| x.partial_cmp(y).unwrap());
    let want = [
        (-3.0, 0.0),
        (-2.0, -0.5),
        (-2.0, 0.5),
        (-0.1, -5.0),
        (-0.1, 5.0),
    ];
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12,
            "{g:?} vs {w:?}"
        );
    }
    let pairs = (0..n - 1).filter(|&i| schur.t()[(i + 1, i)] != 0.0).count();
    assert_eq!(pairs, 2);
}

#[test]
fn defective_and_special_matrices() {
    // Jordan block (eigenvalue -1, multiplicity 8), hidden by a similarity.
    let n = 8;
    let mut j = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        j[(i, i)] = -1.0;
        if i + 1 < n {
            j[(i, i + 1)] = 1.0;
        }
    }
    let mut rng = SplitMix64(3);
    let mut s = rng.matrix(n, n);
    for i in 0..n {
        s[(i, i)] += 3.0;
    }
    let a = &s * &j * s.partial_piv_lu().inverse();
    for m in [j.clone(), a] {
        let mut schur = RealSchur::new(n);
        schur.compute(m.as_ref()).unwrap();
        let (orth, recon) = check_decomposition(m.as_ref(), &schur);
        assert!(orth <= 1e-13 && recon <= 1e-13, "{orth:e} {recon:e}");
    }
    // Zero, identity, a permutation (eigenvalues on the unit circle), already triangular, a
    // companion matrix and a badly scaled matrix.
    let n = 7;
    let mut perm = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        perm[((i + 1) % n, i)] = 1.0;
    }
    let mut tri = rng.matrix(n, n);
    for jj in 0..n {
        for i in (jj + 1)..n {
            tri[(i, jj)] = 0.0;
        }
    }
    let mut companion = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        companion[(0, i)] = -((i + 1) as f64);
        if i + 1 < n {
            companion[(i + 1, i)] = 1.0;
        }
    }
    let mut scaled = rng.matrix(n, n);
    for jj in 0..n {
        for i in 0..n {
            scaled[(i, jj)] *= 10f64.powi(3 * (i as i32 - jj as i32));
        }
    }
    let cases = [
        Mat::<f64>::zeros(n, n),
        Mat::<f64>::identity(n, n),
        perm,
        tri,
        companion,
        scaled,
    ];
    for (k, m) in cases.iter().enumerate() {
        let mut schur = RealSchur::new(n);
        schur.compute(m.as_ref()).unwrap();
        let (orth, recon) = check_decomposition(m.as_ref(), &schur);
        assert!(orth <= 1e-13, "case {k}: {orth:e}");
        if fro(m.as_ref()) > 0.0 {
            assert!(recon <= 1e-13, "case {k}: {recon:e}");
        }
    }
}

#[test]
fn workspace_is_reusable() {
    let mut rng = SplitMix64(11);
    let mut schur = RealSchur::new(9);
    for _ in 0..5 {
        let a = rng.matrix(9, 9);
        schur.compute(a.as_ref()).unwrap();
        let (orth, recon) = check_decomposition(a.as_ref(), &schur);
        assert!(orth <= 1e-13 && recon <= 1e-13);
    }
    assert_eq!(schur.dim(), 9);
}

#[test]
fn errors() {
    let mut schur = RealSchur::new(3);
    let wrong = Mat::<f64>::zeros(3, 2);
    assert_eq!(
        schur.compute(wrong.as_ref()),
        Err(Error::DimensionMismatch {
            what: "matrix to decompose (A)",
            expected: (3, 3),
            found: (3, 2)
        })
    );
    let mut bad = Mat::<f64>::identity(3, 3);
    bad[(2, 1)] = f64::NAN;
    match schur.compute(bad.as_ref()) {
        Err(Error::NonFinite {
            row: 2,
            col: 1,
            value,
            ..
        }) => assert!(value.is_nan()),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    bad[(2, 1)] = f64::INFINITY;
    assert!(matches!(
        schur.compute(bad.as_ref()),
        Err(Error::NonFinite { row: 2, col: 1, .. })
    ));
}
