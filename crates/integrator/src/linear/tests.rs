//! The sparse path against the dense one, and its recorded positions.

use super::*;

/// A tridiagonal SPD matrix (a chain of springs), solved by both paths.
#[test]
fn the_sparse_path_solves_as_the_dense_one() {
    let n = 80;
    let mass: Vec<(usize, usize, f64)> =
        (0..n).map(|i| (i, i, 1.0 + i as f64 / n as f64)).collect();
    let links: Vec<(usize, usize)> = (1..n).map(|i| (i, i - 1)).collect();
    let stiff = |add: &mut dyn FnMut(usize, usize, f64)| {
        for &(i, j) in &links {
            let k = 3.0 + (i % 7) as f64;
            add(i, i, k);
            add(j, j, k);
            add(i, j, -k);
            add(j, i, -k);
        }
    };
    let mut dense_mass = Mat::zeros(n, n);
    for &(i, j, x) in &mass {
        dense_mass[(i, j)] = x;
    }
    let mut dense = Matrices::dense(&dense_mass);
    let mut sparse = Matrices::sparse(n, &mass, &links).unwrap();
    let (mut fd, mut fs) = (dense.new_factor(), sparse.new_factor());
    let rd = dense.factor(&mut fd, 0.5, |add| stiff(add)).unwrap();
    let rs = sparse.factor(&mut fs, 0.5, |add| stiff(add)).unwrap();
    assert!((rd - rs).abs() < 1e-12 * rd);
    let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let (mut xd, mut xs) = (b.clone(), b.clone());
    dense.solve(&mut fd, &mut xd);
    sparse.solve(&mut fs, &mut xs);
    for (a, c) in xd.iter().zip(&xs) {
        assert!((a - c).abs() < 1e-12 * a.abs().max(1.0), "{a} {c}");
    }
    let (mut yd, mut ys) = (vec![0.0; n], vec![0.0; n]);
    dense.mass_product(&b, &mut yd);
    sparse.mass_product(&b, &mut ys);
    assert_eq!(yd, ys);
    // An entry outside the pattern is refused.
    let mut f = sparse.new_factor();
    assert!(sparse.factor(&mut f, 1.0, |add| add(5, 0, 1.0)).is_err());
}

/// The recorded positions serve the sequence they were recorded for, and a system that adds
/// its entries in another order or adds others is assembled by search again: the same
/// matrix either way. A singular matrix names its pivot in the system's own numbering.
#[test]
fn recorded_positions_follow_the_sequence_and_pivots_keep_their_names() {
    let n = 70;
    let mass: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 1.0)).collect();
    let links: Vec<(usize, usize)> = (1..n).map(|i| (i, i - 1)).chain([(n - 1, 0)]).collect();
    let terms = |order: &[(usize, usize)], k: f64, add: &mut dyn FnMut(usize, usize, f64)| {
        for &(i, j) in order {
            add(i, i, k);
            add(j, j, k);
            add(i, j, -k);
            add(j, i, -k);
        }
    };
    let mut sparse = Matrices::sparse(n, &mass, &links).unwrap();
    let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
    let solve = |m: &mut Matrices, order: &[(usize, usize)], k: f64| {
        let mut f = m.new_factor();
        m.factor(&mut f, 1.0, |add| terms(order, k, add)).unwrap();
        let mut x = b.clone();
        m.solve(&mut f, &mut x);
        x
    };
    // Recorded at the first assembly, read at the second.
    let first = solve(&mut sparse, &links, 2.0);
    assert!(sparse_positions(&sparse).recorded);
    assert_eq!(solve(&mut sparse, &links, 2.0), first);
    // Reversed: another sequence, searched and recorded anew; the same matrix.
    let reversed: Vec<_> = links.iter().rev().copied().collect();
    let again = solve(&mut sparse, &reversed, 2.0);
    for (a, c) in first.iter().zip(&again) {
        assert!((a - c).abs() <= 1e-13 * a.abs().max(1.0), "{a} {c}");
    }
    assert!(!sparse_positions(&sparse).recorded);
    assert_eq!(solve(&mut sparse, &reversed, 2.0), again);
    // An entry outside the pattern after a recording is still refused.
    let mut f = sparse.new_factor();
    assert!(sparse.factor(&mut f, 1.0, |add| add(5, 0, 1.0)).is_err());
    // The identity with a zero at DOF 17: the zero pivot is reported at 17, whatever place
    // the ordering gave it.
    let mut f = sparse.new_factor();
    let err = sparse
        .factor(&mut f, 1.0, |add| add(17, 17, -1.0))
        .unwrap_err();
    assert_eq!(err.index, 17);
}

fn sparse_positions(m: &Matrices) -> &Positions {
    match &m.storage {
        Storage::Sparse(s) => &s.positions,
        Storage::Dense { .. } => unreachable!("a sparse matrix"),
    }
}

/// The tangent by value: each value of the sequence added where its entry (or its mirror) is,
/// those of a held DOF left out, gives the factor that the entries added one by one give.
#[test]
fn values_by_sequence_factor_as_the_entries_added_one_by_one() {
    let n = 70;
    let mass: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 2.0)).collect();
    let links: Vec<(usize, usize)> = (1..n).map(|i| (i - 1, i)).collect();
    let k = |i: usize| 3.0 + (i % 5) as f64;
    // Per link: both diagonals, then the coupling once (upper here: its mirror is stored).
    let sequence: Vec<(usize, usize)> = links
        .iter()
        .flat_map(|&(i, j)| [(i, i), (j, j), (i, j)])
        .collect();
    let held: Vec<bool> = (0..n).map(|i| i == 7).collect();
    let mut by_value = Matrices::sparse(n, &mass, &links).unwrap();
    assert!(by_value.take_sequence(&sequence, &held));
    assert!(by_value.by_values());
    let mut by_entry = Matrices::sparse(n, &mass, &links).unwrap();
    let (mut fv, mut fe) = (by_value.new_factor(), by_entry.new_factor());
    let rv = by_value
        .factor_values(&mut fv, 0.5, |values| {
            for (m, &(i, j)) in links.iter().enumerate() {
                values[3 * m..3 * m + 3].copy_from_slice(&[k(i), k(j), -k(i)]);
            }
        })
        .unwrap();
    let re = by_entry
        .factor(&mut fe, 0.5, |add| {
            for &(i, j) in &links {
                for (r, c, x) in [(i, i, k(i)), (j, j, k(j)), (i, j, -k(i)), (j, i, -k(i))] {
                    if !held[r] && !held[c] {
                        add(r, c, x);
                    }
                }
            }
        })
        .unwrap();
    assert_eq!(rv, re);
    let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
    let (mut xv, mut xe) = (b.clone(), b);
    by_value.solve(&mut fv, &mut xv);
    by_entry.solve(&mut fe, &mut xe);
    assert_eq!(xv, xe);
    // The held DOF keeps its inertia alone: x_7 = b_7 / (0.5 M_77).
    assert_eq!(xv[7], 7f64.cos() / 1.0);
    // A sequence with an entry outside the pattern is not taken.
    assert!(!by_entry.take_sequence(&[(0, 5)], &[]));
}
