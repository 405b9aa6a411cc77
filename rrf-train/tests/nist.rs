//! Every shipped NIST StRD problem from both starts (the files in
//! `tests/data/nist/`, the NIST StRD files with their certified values). Runs in a few
//! seconds because the workspace builds rrf-train with opt-level 2 in test.

use rrf_train::LevenbergMarquardt;
use rrf_train::nist::{NistModel, NistProblem};

#[test]
fn all_shipped_problems_from_both_starts() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nist");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "dat"))
        .collect();
    paths.sort();
    assert_eq!(paths.len(), 16);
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
