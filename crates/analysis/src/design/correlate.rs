//! Correlated tolerances: a Gaussian copula on the unit cube (Nelsen, An Introduction to
//! Copulas, 2006, sec. 2.3: `u' = Phi(L Phi^-1(u))`, `L L^T` the correlation matrix), and for a
//! Latin hypercube Iman and Conover's rank reordering (Commun. Stat. B 11(3), 1982), which
//! induces the correlation while every column keeps its values and so its strata.

use super::normal;

/// The lower Cholesky factor of the symmetric `c` (row-major, `d x d`) (Golub & Van Loan,
/// Matrix Computations, Algorithm 4.2.1), or `None` when `c` is not positive definite.
pub fn cholesky(c: &[f64], d: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum();
            if i == j {
                let pivot = c[i * d + i] - s;
                if pivot <= 1e-12 {
                    return None;
                }
                l[i * d + i] = pivot.sqrt();
            } else {
                l[i * d + j] = (c[i * d + j] - s) / l[j * d + j];
            }
        }
    }
    Some(l)
}

/// `y = L x` for the lower triangular `l`.
fn lower_times(l: &[f64], x: &[f64]) -> Vec<f64> {
    let d = x.len();
    (0..d)
        .map(|i| (0..=i).map(|k| l[i * d + k] * x[k]).sum())
        .collect()
}

/// `x` with `L x = b` for the lower triangular `l` (forward substitution).
fn lower_solve(l: &[f64], b: &[f64]) -> Vec<f64> {
    let d = b.len();
    let mut x = vec![0.0; d];
    for i in 0..d {
        let s: f64 = (0..i).map(|k| l[i * d + k] * x[k]).sum();
        x[i] = (b[i] - s) / l[i * d + i];
    }
    x
}

/// The rows of the unit cube `rows` through the Gaussian copula with factor `l`.
pub fn copula(rows: &mut [Vec<f64>], l: &[f64]) {
    for row in rows {
        let z: Vec<f64> = row.iter().map(|&u| normal::quantile(u)).collect();
        for (u, z) in row.iter_mut().zip(lower_times(l, &z)) {
            // Phi(z) rounds to 0 or 1 only past 8 sd: keep the point inside the cube.
            *u = normal::cdf(z).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
        }
    }
}

/// The ranks of `x` (0 for the smallest), ties broken by position.
fn ranks(x: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]).then(a.cmp(&b)));
    let mut rank = vec![0; x.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i] = r;
    }
    rank
}

/// Iman and Conover's reordering of the columns of `rows` towards the correlation with factor
/// `l`: van der Waerden scores in each column's current rank order, their sample correlation
/// factored as `Q Q^T`, the scores mapped by `L Q^-1`, and each column's own values put in
/// the ranks of its mapped scores.
pub fn iman_conover(rows: &mut [Vec<f64>], l: &[f64]) {
    let n = rows.len();
    let Some(d) = rows.first().map(Vec::len) else {
        return;
    };
    if n < 2 {
        return;
    }
    let column = |rows: &[Vec<f64>], j: usize| rows.iter().map(|r| r[j]).collect::<Vec<f64>>();
    let scores: Vec<Vec<f64>> = (0..d)
        .map(|j| {
            ranks(&column(rows, j))
                .iter()
                .map(|&r| normal::quantile((r as f64 + 1.0) / (n as f64 + 1.0)))
                .collect()
        })
        .collect();
    // The scores' sample correlation (each column has mean 0 by symmetry of the scores).
    let norm: Vec<f64> = scores
        .iter()
        .map(|s| s.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let mut e = vec![0.0; d * d];
    for a in 0..d {
        for b in 0..d {
            let dot: f64 = scores[a].iter().zip(&scores[b]).map(|(x, y)| x * y).sum();
            e[a * d + b] = dot / (norm[a] * norm[b]);
        }
    }
    // The scores of n points in d columns are correlated by chance; when that matrix is not
    // positive definite (d close to n), the scores are kept as they are.
    let Some(q) = cholesky(&e, d) else {
        return;
    };
    let mapped: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let s: Vec<f64> = (0..d).map(|j| scores[j][i]).collect();
            lower_times(l, &lower_solve(&q, &s))
        })
        .collect();
    for j in 0..d {
        let mut values = column(rows, j);
        values.sort_by(f64::total_cmp);
        let target = ranks(&mapped.iter().map(|m| m[j]).collect::<Vec<f64>>());
        for (row, &r) in rows.iter_mut().zip(&target) {
            row[j] = values[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_factors_and_refuses() {
        let c = [4.0, 2.0, 2.0, 3.0];
        let l = cholesky(&c, 2).unwrap();
        assert_eq!(l, vec![2.0, 0.0, 1.0, 2f64.sqrt()]);
        assert!(cholesky(&[1.0, 1.0, 1.0, 1.0], 2).is_none());
        let x = lower_solve(&l, &lower_times(&l, &[0.3, -1.2]));
        assert!((x[0] - 0.3).abs() < 1e-15 && (x[1] + 1.2).abs() < 1e-15);
    }
}
