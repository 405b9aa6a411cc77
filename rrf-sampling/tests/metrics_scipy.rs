//! The metrics against values computed by scipy 1.17.1 / numpy 2.4
//! (`scipy.stats.qmc.discrepancy` with `method="CD"` and `"WD"`,
//! `scipy.spatial.distance.pdist(x).min()`,
//! `abs(corrcoef(x.T))[triu_indices(d, 1)].max()`), including the values
//! documented in scipy's `discrepancy` docstring.

use approx::assert_relative_eq;
use rrf_sampling::{Design, SamplingError, metrics};

struct Case {
    dims: usize,
    points: &'static [f64],
    cd2: f64,
    wd2: f64,
    min_distance: f64,
    max_abs_correlation: f64,
}

const CASES: [Case; 2] = [
    // qmc.LatinHypercube(d=3, rng=0).random(10)
    Case {
        dims: 3,
        points: &[
            0.405706244711712,
            0.9683662847614501,
            0.3277657411350175,
            0.18743969145673067,
            0.157702363748503,
            0.8351961902412718,
            0.7943322757969398,
            0.6181082963594821,
            0.5731303279411584,
            0.8320752643132903,
            0.31453242631099376,
            0.9910025904351422,
            0.20891347918452677,
            0.8078708468931168,
            0.48833561397679237,
            0.6491250440700214,
            0.7331627235866798,
            0.7992985414763926,
            0.5556442846581915,
            0.2533532067242675,
            0.07998320467892578,
            0.9355313556918737,
            0.5525131765473257,
            0.6529413149834776,
            0.37780228073326577,
            0.012789727540780883,
            0.12368936513083281,
            0.06377515507332518,
            0.4347965304045225,
            0.2355401057759849,
        ],
        cd2: 0.01535943239753812,
        wd2: 0.029800808447865812,
        min_distance: 0.1749562618456863,
        max_abs_correlation: 0.4112808608820778,
    },
    // np.random.default_rng(5).random((7, 4)): not a Latin hypercube
    Case {
        dims: 4,
        points: &[
            0.8050029237453802,
            0.8079407897364937,
            0.515325561042142,
            0.2858013800881416,
            0.053930702381656426,
            0.38336888078551823,
            0.40847320541999865,
            0.045275193902445166,
            0.04875771072716806,
            0.9991761150650714,
            0.6523691115879877,
            0.23451020166982395,
            0.43494755222514203,
            0.9741861932592554,
            0.8976776081085488,
            0.844231037608741,
            0.39240466433477816,
            0.4930230187317426,
            0.676689351831066,
            0.06080271295805606,
            0.5555961169207234,
            0.27145160453010153,
            0.8796511733349222,
            0.06421443731219101,
            0.679181533021365,
            0.8700885023275033,
            0.2273185251609081,
            0.895448239414126,
        ],
        cd2: 0.1722341753205976,
        wd2: 0.24165723361927993,
        min_distance: 0.3419509945001736,
        max_abs_correlation: 0.7066339837560324,
    },
];

#[test]
fn metrics_match_scipy() {
    for c in &CASES {
        let (p, d) = (c.points, c.dims);
        assert_relative_eq!(metrics::centered_discrepancy(p, d).unwrap(), c.cd2, max_relative = 1e-13);
        assert_relative_eq!(metrics::wrap_around_discrepancy(p, d).unwrap(), c.wd2, max_relative = 1e-13);
        assert_relative_eq!(metrics::min_distance(p, d).unwrap(), c.min_distance, max_relative = 1e-14);
        assert_relative_eq!(metrics::max_abs_correlation(p, d).unwrap(), c.max_abs_correlation, max_relative = 1e-12);
        // The same numbers through a Design.
        let design = Design::from_unit(p.to_vec(), &vec![0.0; d], &vec![1.0; d]).unwrap();
        assert_relative_eq!(design.centered_discrepancy(), c.cd2, max_relative = 1e-13);
        assert_relative_eq!(design.wrap_around_discrepancy(), c.wd2, max_relative = 1e-13);
        assert_relative_eq!(design.min_distance().unwrap(), c.min_distance, max_relative = 1e-14);
    }
    assert!(Design::from_unit(CASES[0].points.to_vec(), &[0.0; 3], &[1.0; 3]).unwrap().is_latin_hypercube());
}

#[test]
fn scipy_docstring_values() {
    // space = [[1, 3], [2, 6], [3, 2], [4, 5], [5, 1], [6, 4]] scaled from
    // [0.5, 6.5]² to the unit square.
    let grid = [[1, 3], [2, 6], [3, 2], [4, 5], [5, 1], [6, 4]];
    let unit: Vec<f64> = grid.iter().flatten().map(|&v| (f64::from(v) - 0.5) / 6.0).collect();
    assert_relative_eq!(metrics::centered_discrepancy(&unit, 2).unwrap(), 0.008142039609053464, max_relative = 1e-13);
    assert_relative_eq!(metrics::centered_discrepancy(&[0.5], 1).unwrap(), 1.0 / 12.0, max_relative = 1e-14);
}

#[test]
fn metrics_reject_bad_point_sets() {
    assert!(matches!(metrics::centered_discrepancy(&[0.2, 0.3, 0.4], 2), Err(SamplingError::DimensionMismatch { .. })));
    assert!(matches!(
        metrics::wrap_around_discrepancy(&[0.2, -0.3], 2),
        Err(SamplingError::InvalidCoordinate { row: 0, column: 1, .. })
    ));
    assert!(matches!(metrics::min_distance(&[0.2, f64::NAN], 1), Err(SamplingError::InvalidCoordinate { .. })));
    assert!(matches!(metrics::centered_discrepancy(&[], 1), Err(SamplingError::DimensionMismatch { .. })));
}
