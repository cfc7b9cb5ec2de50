use super::*;

fn params(texts: &[&str]) -> Vec<Param> {
    texts.iter().map(|t| t.parse().unwrap()).collect()
}

fn design(texts: &[&str], method: Method, n: usize, seed: u64, correlate: &[&str]) -> Design {
    let correlate: Vec<String> = correlate.iter().map(|c| (*c).to_owned()).collect();
    Design::new(params(texts), method, n, seed, &correlate).unwrap()
}

fn column(rows: &[Vec<f64>], j: usize) -> Vec<f64> {
    rows.iter().map(|r| r[j]).collect()
}

/// Pearson's sample correlation of `x` and `y`.
fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let syy: f64 = y.iter().map(|b| (b - my) * (b - my)).sum();
    sxy / (sxx * syy).sqrt()
}

/// Whether each of the `n` equal cells of [0, 1) holds exactly one of `u`.
fn one_per_stratum(u: &[f64]) -> bool {
    let n = u.len();
    let mut seen = vec![false; n];
    for &x in u {
        let k = (x * n as f64).floor() as usize;
        if k >= n || seen[k] {
            return false;
        }
        seen[k] = true;
    }
    true
}

#[test]
fn a_latin_hypercube_holds_one_sample_in_every_stratum_of_every_parameter() {
    let d = design(
        &["a=uniform(0,1)", "b=uniform(0,1)", "c=uniform(0,1)"],
        Method::Lhs,
        97,
        7,
        &[],
    );
    let rows = d.draw();
    assert_eq!(rows.len(), 97);
    for j in 0..3 {
        assert!(one_per_stratum(&column(&rows, j)), "column {j}");
    }
    // Through a quantile function the strata are those of probability: Phi of a normal
    // column's standardised values is stratified too.
    let rows = design(&["x=normal(5,2)"], Method::Lhs, 50, 1, &[]).draw();
    let p: Vec<f64> = rows
        .iter()
        .map(|r| normal::cdf((r[0] - 5.0) / 2.0))
        .collect();
    assert!(one_per_stratum(&p));
}

#[test]
fn sobol_points_fill_every_dyadic_cell_of_each_dimension() {
    // The first 2^m points of a (scrambled) Sobol sequence put one point in each interval
    // [k 2^-m, (k + 1) 2^-m) of every one-dimensional projection.
    let rows = design(
        &["a=uniform(0,1)", "b=uniform(0,1)"],
        Method::Sobol,
        64,
        3,
        &[],
    )
    .draw();
    for j in 0..2 {
        assert!(one_per_stratum(&column(&rows, j)), "dimension {j}");
    }
    assert!(
        design(&["a=uniform(0,1)"], Method::Sobol, 48, 0, &[])
            .warnings()
            .len()
            == 1
    );
    assert!(
        design(&["a=uniform(0,1)"], Method::Sobol, 64, 0, &[])
            .warnings()
            .is_empty()
    );
}

#[test]
fn saltelli_rows_come_in_salib_order() {
    let d = design(
        &["a=uniform(0,1)", "b=uniform(0,1)", "c=uniform(0,1)"],
        Method::Saltelli,
        8,
        5,
        &[],
    );
    let rows = d.draw();
    assert_eq!((rows.len(), d.rows()), (8 * 5, 40));
    for block in rows.chunks(5) {
        let (a, b) = (&block[0], &block[4]);
        for j in 0..3 {
            let ab = &block[1 + j];
            for k in 0..3 {
                assert_eq!(ab[k], if k == j { b[k] } else { a[k] }, "AB_{j}[{k}]");
            }
            assert_ne!(a[j], b[j]);
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_values_and_another_seed_others() {
    for method in Method::ALL {
        let texts = [
            "meshes[0].backlash=normal(1e-4,1e-5)",
            "springs[0].damping=loguniform(1,100)",
        ];
        let a = design(&texts, method, 16, 42, &[]).draw();
        assert_eq!(a, design(&texts, method, 16, 42, &[]).draw(), "{method:?}");
        assert_ne!(a, design(&texts, method, 16, 43, &[]).draw(), "{method:?}");
        assert!(a.iter().flatten().all(|x| x.is_finite()));
    }
}

#[test]
fn correlated_tolerances_have_their_correlation_and_a_hypercube_keeps_its_strata() {
    // Iman-Conover on a hypercube of normals: the sample correlation of n = 2000 points scatters
    // by (1 - rho^2) / sqrt(n) = 0.008 about its target; 5 of those.
    let texts = ["a=normal(0,1)", "b=normal(10,3)"];
    let rows = design(&texts, Method::Lhs, 2000, 11, &["a,b=0.8"]).draw();
    let r = pearson(&column(&rows, 0), &column(&rows, 1));
    assert!((r - 0.8).abs() < 0.04, "lhs: {r}");
    for (j, (mean, sd)) in [(0.0, 1.0), (10.0, 3.0)].into_iter().enumerate() {
        let p: Vec<f64> = rows
            .iter()
            .map(|x| normal::cdf((x[j] - mean) / sd))
            .collect();
        assert!(one_per_stratum(&p), "column {j} lost its strata");
    }
    // The Gaussian copula on independent draws: (1 - 0.25) / sqrt(4000) = 0.012; 5 of those.
    let rows = design(&texts, Method::Random, 4000, 2, &["b,a=-0.5"]).draw();
    let r = pearson(&column(&rows, 0), &column(&rows, 1));
    assert!((r + 0.5).abs() < 0.06, "random: {r}");
}

#[test]
fn linked_paths_are_told_apart_in_a_correlation() {
    let texts = [
        "meshes[0].backlash,meshes[1].backlash=normal(1e-4,1e-5)",
        "x=normal(0,1)",
    ];
    let d = design(
        &texts,
        Method::Random,
        4,
        0,
        &["meshes[0].backlash,meshes[1].backlash,x=0.3"],
    );
    assert_eq!(d.correlations, vec![(0, 1, 0.3)]);
}

#[test]
fn bad_designs_are_refused_naming_their_flag() {
    let two = || params(&["a=normal(0,1)", "b=normal(0,1)"]);
    let flag = |r: Result<Design, Failure>| match r {
        Err(Failure::Flag { flag, .. }) => flag,
        other => panic!("{other:?}"),
    };
    let c = |texts: &[&str]| texts.iter().map(|t| (*t).to_owned()).collect::<Vec<_>>();
    assert_eq!(flag(Design::new(two(), Method::Lhs, 0, 0, &[])), "--n");
    assert_eq!(
        flag(Design::new(two(), Method::Sobol, 1 << 17, 0, &[])),
        "--n"
    );
    assert_eq!(
        flag(Design::new(two(), Method::Lhs, 8, 0, &c(&["a,b=1"]))),
        "--correlate"
    );
    assert_eq!(
        flag(Design::new(two(), Method::Lhs, 8, 0, &c(&["a,b=-1.5"]))),
        "--correlate"
    );
    assert_eq!(
        flag(Design::new(two(), Method::Lhs, 8, 0, &c(&["a,z=0.5"]))),
        "--correlate"
    );
    assert_eq!(
        flag(Design::new(two(), Method::Lhs, 8, 0, &c(&["a,a=0.5"]))),
        "--correlate"
    );
    assert_eq!(
        flag(Design::new(two(), Method::Saltelli, 8, 0, &c(&["a,b=0.5"]))),
        "--correlate"
    );
    let three = params(&["a=normal(0,1)", "b=normal(0,1)", "c=normal(0,1)"]);
    let not_definite = c(&["a,b=0.9", "b,c=0.9", "a,c=-0.9"]);
    assert_eq!(
        flag(Design::new(three, Method::Lhs, 8, 0, &not_definite)),
        "--correlate"
    );
    for bad in [
        "a",
        "a=normal(0,0)",
        "a=uniform(2,1)",
        "a=loguniform(0,1)",
        "a=truncnormal(0,1,1,1)",
    ] {
        assert!(
            matches!(bad.parse::<Param>(), Err(Failure::Flag { .. })),
            "{bad}"
        );
    }
    assert!(matches!(
        "euler".parse::<Method>(),
        Err(Failure::Flag { .. })
    ));
}
