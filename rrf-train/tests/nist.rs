//! Every shipped NIST StRD problem from both starts (the files in
//! `tests/data/nist/`, the NIST StRD files with their certified values). Runs in a few
//! seconds because the workspace builds rrf-train with opt-level 2 in test.

use rrf_train::LevenbergMarquardt;
use rrf_train::nist::{NistModel, NistProblem};

fn shipped() -> Vec<std::path::PathBuf> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nist");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "dat"))
        .collect();
    paths.sort();
    paths
}

#[test]
fn all_shipped_problems_from_both_starts() {
    let paths = shipped();
    assert_eq!(paths.len(), 17);
    let solver = LevenbergMarquardt::new();
    let mut lres = Vec::new();
    for path in paths {
        let mut p = NistProblem::read(&path).unwrap();
        for start in 1..=2 {
            let o = p.fit(&solver, start).unwrap();
            let name = p.name();
            assert!(o.report.was_successful(), "{name} start {start}: {:?}", o.report.termination);
            assert!(o.lre_params >= 6.0, "{name} start {start}: parameter LRE {}", o.lre_params);
            // Lanczos1's certified RSS (1.4e-25) is below what double
            // precision residuals can resolve; its parameters still count.
            if p.model != NistModel::Lanczos1 {
                assert!(o.lre_rss >= 6.0, "{name} start {start}: RSS LRE {}", o.lre_rss);
            }
            lres.push(o.lre_params);
        }
    }
    let mean = lres.iter().sum::<f64>() / lres.len() as f64;
    assert!(mean >= 9.5, "mean LRE {mean}");
}

/// Badly scaled variants: parameter `j` divided by `10^(±k)` (alternating
/// signs) and the model rescaled to match, so the problem is the same and
/// only its units change, by up to 24 decades between two parameters. Every
/// problem, both starts, every scale: parameter LRE ≥ 6 and no NaN.
#[test]
fn badly_scaled_variants_from_both_starts() {
    let solver = LevenbergMarquardt::new();
    for path in shipped() {
        let mut p = NistProblem::read(&path).unwrap();
        for k in [-12, -6, 6, 12] {
            let scale: Vec<f64> = (0..p.certified.len()).map(|j| 10f64.powi(if j % 2 == 0 { k } else { -k })).collect();
            for start in 1..=2 {
                let o = p.fit_scaled(&solver, start, &scale).unwrap();
                let name = p.name();
                assert!(o.params.iter().all(|v| v.is_finite()), "{name} 10^{k} start {start}: {:?}", o.params);
                assert!(
                    o.lre_params >= 6.0,
                    "{name} 10^{k} start {start}: LRE {} {:?}",
                    o.lre_params,
                    o.report.termination
                );
            }
        }
    }
}
