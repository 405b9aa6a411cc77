//! The CSV sample file: round trips, and errors that name line and column.

mod common;

use proptest::prelude::*;
use rrf_core::{
    CoreError, Layout,
    data::{CsvProblem, Dataset},
};

fn read(text: &str) -> Result<Dataset, CoreError> {
    Dataset::from_csv_reader(text.as_bytes(), "test.csv", None)
}

/// The line, column and problem of a CSV error.
fn where_(text: &str) -> (usize, usize, CsvProblem) {
    match read(text).unwrap_err() {
        CoreError::Csv { line, column, problem, origin } => {
            assert_eq!(origin, "test.csv");
            (line, column, problem)
        }
        other => panic!("expected a CSV error, got {other}"),
    }
}

const HEADER: &str = "px,py,pz,vx,vy,vz,lx,ly,lz,nx,ny,nz,a0,r,g,b";
const ROW: &str = "0,1,2,0,0,1,0.5,0.5,0.5,0,1,0,0.8,0.1,0.2,0.3";

fn with_rows(rows: &[&str]) -> String {
    let mut s = format!("{HEADER}\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

#[test]
fn reads_a_valid_file() {
    let d = read(&with_rows(&[ROW, "", ROW])).unwrap();
    assert_eq!(d.len(), 2);
    assert_eq!(d.layout(), Layout::new(1).unwrap());
    assert_eq!(d.input(12).unwrap(), &[0.8, 0.8]);
    assert_eq!(d.target(2).unwrap(), &[0.3, 0.3]);
    assert!(d.objects().is_none());
}

#[test]
fn column_order_is_free_and_object_is_optional() {
    let text = "object, r,g,b ,nz,ny,nx,lz,ly,lx,vz,vy,vx,pz,py,px\r\n7,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15\r\n";
    let d = read(text).unwrap();
    assert_eq!(d.layout().n_p(), 0);
    assert_eq!(d.objects(), Some(&[7][..]));
    let s = d.sample(0).unwrap();
    assert_eq!(s.x_p.to_array(), [15.0, 14.0, 13.0]);
    assert_eq!(s.rgb.to_array(), [1.0, 2.0, 3.0]);
    // A UTF-8 byte-order mark before the header is accepted.
    assert!(read(&format!("\u{feff}{}", with_rows(&[ROW]))).is_ok());
}

#[test]
fn header_errors_name_the_column() {
    assert_eq!(where_(""), (0, 0, CsvProblem::Empty));
    assert_eq!(where_("\n\n"), (2, 0, CsvProblem::Empty));
    let (line, col, p) = where_("px,py,pz,vx,vy,vz,lx,ly,lz,nx,ny,nz,r,g\n");
    assert_eq!((line, col), (1, 0));
    assert_eq!(p, CsvProblem::MissingColumn { name: "b".into() });
    let (line, col, p) = where_(&HEADER.replace("vy", "vw"));
    assert_eq!((line, col), (1, 5));
    assert_eq!(p, CsvProblem::UnknownColumn { name: "vw".into() });
    let (line, col, p) = where_(&format!("{HEADER},px"));
    assert_eq!((line, col), (1, 17));
    assert_eq!(p, CsvProblem::DuplicateColumn { name: "px".into() });
    let (line, col, p) = where_(&HEADER.replace("a0", "a0,a2"));
    assert_eq!((line, col), (1, 14));
    assert_eq!(p, CsvProblem::ParameterGap { present: "a2".into(), missing: "a1".into() });
    let e = Dataset::from_csv_reader(with_rows(&[ROW]).as_bytes(), "x.csv", Some(Layout::new(3).unwrap())).unwrap_err();
    assert!(
        matches!(e, CoreError::Csv { line: 1, problem: CsvProblem::LayoutMismatch { expected: 3, found: 1 }, .. }),
        "{e}"
    );
}

#[test]
fn row_errors_name_line_and_column() {
    // Too few fields: the first missing column.
    let (line, col, p) = where_(&with_rows(&[ROW, "0,1,2"]));
    assert_eq!((line, col), (3, 4));
    assert_eq!(p, CsvProblem::FieldCount { expected: 16, found: 3 });
    // Too many: the first extra column.
    let (line, col, p) = where_(&with_rows(&[&format!("{ROW},9")]));
    assert_eq!((line, col), (2, 17));
    assert_eq!(p, CsvProblem::FieldCount { expected: 16, found: 17 });
    // Not a number, in column 5 (vy).
    let (line, col, p) = where_(&with_rows(&[ROW, ROW, &ROW.replacen("0,0,1", "0,x1,1", 1)]));
    assert_eq!((line, col), (4, 5));
    assert_eq!(p, CsvProblem::NotANumber { name: "vy".into(), text: "x1".into() });
    // An empty field is not a number either.
    let (_, col, _) = where_(&with_rows(&[&ROW.replacen("0.8", "", 1)]));
    assert_eq!(col, 13);
    // NaN, infinities and overflow to infinity.
    for bad in ["NaN", "inf", "-infinity", "1e39"] {
        let (line, col, p) = where_(&with_rows(&[&ROW.replace("0.3", bad)]));
        assert_eq!((line, col), (2, 16), "{bad}");
        assert_eq!(p, CsvProblem::NonFinite { name: "b".into(), text: bad.into() });
    }
    // Object ids.
    let text = format!("object,{HEADER}\n1,{ROW}\n-1,{ROW}\n");
    let (line, col, p) = where_(&text);
    assert_eq!((line, col), (3, 1));
    assert_eq!(p, CsvProblem::BadObjectId { text: "-1".into() });
    // Bytes that are not UTF-8.
    let mut bytes = with_rows(&[ROW]).into_bytes();
    bytes.extend_from_slice(b"\xff\xfe\n");
    let e = Dataset::from_csv_reader(&bytes[..], "b.csv", None).unwrap_err();
    assert!(matches!(e, CoreError::Csv { line: 3, problem: CsvProblem::NotUtf8, .. }), "{e}");
}

#[test]
fn messages_say_what_and_where() {
    let e = read(&with_rows(&[&ROW.replacen("0.8", "eight", 1)])).unwrap_err();
    assert_eq!(e.to_string(), "test.csv: line 2, column 13: column 'a0': expected a number, found 'eight'");
    let e = Dataset::read_csv("/definitely/not/here.csv").unwrap_err();
    assert!(matches!(e, CoreError::Io { .. }) && e.to_string().contains("/definitely/not/here.csv"));
}

#[test]
fn variance_columns_are_optional_all_three_and_checked() {
    let text = format!("var_b,{HEADER},var_r,var_g\n0.5,{ROW},0,0.25\n");
    let d = read(&text).unwrap();
    assert!(d.has_variance());
    assert_eq!(d.variance(0).unwrap(), &[0.0]);
    assert_eq!(d.variance(1).unwrap(), &[0.25]);
    assert_eq!(d.variance(2).unwrap(), &[0.5]);
    assert!(!read(&with_rows(&[ROW])).unwrap().has_variance());
    // Two of three.
    let (line, col, p) = where_(&format!("{HEADER},var_r,var_b\n{ROW},0,0\n"));
    assert_eq!((line, col), (1, 17));
    assert_eq!(p, CsvProblem::PartialVariance { present: "var_r".into(), missing: "var_g".into() });
    // Negative and non-finite values.
    let header = format!("{HEADER},var_r,var_g,var_b");
    let (line, col, p) = where_(&format!("{header}\n{ROW},0,0,0\n{ROW},0,-1e-9,0\n"));
    assert_eq!((line, col), (3, 18));
    assert_eq!(p, CsvProblem::NegativeVariance { name: "var_g".into(), text: "-1e-9".into() });
    let (line, col, p) = where_(&format!("{header}\n{ROW},0,0,inf\n"));
    assert_eq!((line, col), (2, 19));
    assert_eq!(p, CsvProblem::NonFinite { name: "var_b".into(), text: "inf".into() });
    // -0 is not negative.
    assert!(read(&format!("{header}\n{ROW},-0,0,0\n")).is_ok());
    let e = read(&format!("{header}\n{ROW},0,-2,0\n")).unwrap_err();
    assert_eq!(e.to_string(), "test.csv: line 2, column 18: column 'var_g': '-2' is negative, a variance must be >= 0");
}

#[test]
fn overlong_lines_are_refused() {
    let long = "1".repeat(rrf_core::data::MAX_LINE_BYTES + 10);
    let (line, _, p) = where_(&with_rows(&[&long]));
    assert_eq!(line, 2);
    assert!(matches!(p, CsvProblem::LineTooLong { .. }));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn csv_round_trip_is_exact(seed in any::<u64>(), n_p in 0usize..5, len in 0usize..30, objects in prop::option::of(1u32..5)) {
        let d = common::random_dataset(seed, n_p, len, objects);
        let mut text = Vec::new();
        d.write_csv_to(&mut text).unwrap();
        let back = Dataset::from_csv_reader(&text[..], "rt", Some(d.layout())).unwrap();
        prop_assert_eq!(&back, &d);
        let bin = Dataset::from_bytes(&d.to_bytes().unwrap(), "rt").unwrap();
        prop_assert_eq!(bin, d.clone());
        let d = common::with_random_variance(d, seed);
        let mut text = Vec::new();
        d.write_csv_to(&mut text).unwrap();
        let back = Dataset::from_csv_reader(&text[..], "rt", Some(d.layout())).unwrap();
        prop_assert_eq!(&back, &d);
        let bin = Dataset::from_bytes(&d.to_bytes().unwrap(), "rt").unwrap();
        prop_assert_eq!(bin, d);
    }

    #[test]
    fn any_f32_survives_the_text_form(x in prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO) {
        let text = with_rows(&[&ROW.replace("0.3", &format!("{x:?}"))]);
        let d = read(&text).unwrap();
        prop_assert_eq!(d.target(2).unwrap()[0].to_bits(), x.to_bits());
    }
}

#[test]
fn files_are_written_atomically_and_read_back() {
    let dir = std::env::temp_dir().join(format!("rrf-core-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("samples.csv");
    let d = common::random_dataset(3, 3, 100, Some(3));
    d.write_csv(&path).unwrap();
    assert_eq!(Dataset::read_csv(&path).unwrap(), d);
    assert_eq!(Dataset::read_csv_with_layout(&path, d.layout()).unwrap(), d);
    let bin = dir.join("samples.rrfs");
    d.save_bin(&bin).unwrap();
    assert_eq!(Dataset::load_bin(&bin).unwrap(), d);
    std::fs::remove_dir_all(&dir).unwrap();
}
