//! Faults while writing: `rrf train`, `extract` and `render` killed
//! (SIGKILL) at moments spread over a run leave at their output path either
//! the previous file or the complete new one, never a part of one; a write
//! that fails for lack of space (`ulimit -f 0` with SIGXFSZ ignored, so the
//! write returns EFBIG as on a full disk) gives one line `error: ...`, exit
//! status 1, the previous file untouched and no temporary file left.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const PREVIOUS: &[u8] = b"the previous file, which a failed run must leave as it is\n";

fn rrf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rrf"))
}

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rrf-faults-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The files of `dir` other than `keep` and the run's temporary files
/// (`.NAME.tmp-…`, which a killed process cannot remove).
fn strays(dir: &Path, keep: &[&Path]) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !keep.contains(&p.as_path()))
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect()
}

/// Runs `command` (which writes `out`) once to the end, then again from a
/// previous file, killed at 24 moments spread from its start to past its end
/// (the outputs are large enough, up to a few MB, that some land while the
/// file is written):
/// each time `out` must hold the previous bytes or the complete run's.
fn killed_runs_leave_the_old_or_the_new_file(what: &str, out: &Path, keep: &[&Path], command: impl Fn() -> Command) {
    let start = Instant::now();
    let o = command().output().unwrap();
    let full = start.elapsed();
    assert!(o.status.success(), "{what}: {}", String::from_utf8_lossy(&o.stderr));
    let complete = std::fs::read(out).unwrap();
    let mut outcomes = [0usize; 2];
    for k in 0..24 {
        std::fs::write(out, PREVIOUS).unwrap();
        let mut child = command().stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        std::thread::sleep(full.mul_f64(f64::from(k) / 20.0));
        // Child::kill sends SIGKILL on Unix; a child that has finished is fine.
        let _ = child.kill();
        child.wait().unwrap();
        let now = std::fs::read(out).unwrap();
        if now == PREVIOUS {
            outcomes[0] += 1;
        } else {
            assert!(now == complete, "{what} killed at {k}/20 of its run: {} bytes, neither file", now.len());
            outcomes[1] += 1;
        }
    }
    // A kill at the start leaves the previous file.
    assert!(outcomes[0] > 0, "{what}: {outcomes:?}");
    let mut keep = keep.to_vec();
    keep.push(out);
    assert!(strays(out.parent().unwrap(), &keep).is_empty(), "{what}");
}

/// `command` run under `ulimit -f 0` (SIGXFSZ ignored): the write fails.
fn with_no_space(command: &Command) -> Command {
    let mut line = String::from("trap '' XFSZ; ulimit -f 0; exec");
    for word in std::iter::once(command.get_program()).chain(command.get_args()) {
        line.push_str(" '");
        line.push_str(&word.to_string_lossy().replace('\'', r"'\''"));
        line.push('\'');
    }
    let mut c = Command::new("bash");
    c.args(["-c", &line]);
    c
}

/// The names of the temporary files in `dir`.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

fn a_full_disk_is_one_line_and_status_1(what: &str, out: &Path, command: &Command) {
    std::fs::write(out, PREVIOUS).unwrap();
    let before = temporaries(out.parent().unwrap());
    let o = with_no_space(command).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{what}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{what}: {stderr}");
    assert!(stderr.starts_with("error: ") && stderr.contains(&*out.to_string_lossy()), "{what}: {stderr}");
    assert_eq!(std::fs::read(out).unwrap(), PREVIOUS, "{what}");
    // Those of the killed runs above may remain; this one removed its own.
    assert_eq!(temporaries(out.parent().unwrap()), before, "{what}");
}

fn extract_command(out: &Path) -> Command {
    let mut c = rrf();
    c.args(["extract", "--scene"]).arg(cornell());
    c.args(["--configs", "24", "--dirs", "256", "--spp", "1", "--seed", "3", "--out"]).arg(out);
    c
}

fn train_command(samples: &Path, out: &Path) -> Command {
    let mut c = rrf();
    c.args(["train", "--samples"]).arg(samples).arg("--out").arg(out);
    c.args(["--hidden", "4", "--max-depth", "0", "--max-iterations", "40", "--ensemble", "1", "--seed", "1"]);
    c
}

fn render_command(out: &Path) -> Command {
    let mut c = rrf();
    c.args(["render", "--scene"]).arg(cornell());
    c.args(["--mode", "full", "--spp", "1", "--width", "256", "--height", "192", "--out"]).arg(out);
    c
}

#[test]
fn extract_killed_or_out_of_space() {
    let d = dir("extract");
    let out = d.join("samples.csv");
    killed_runs_leave_the_old_or_the_new_file("extract", &out, &[], || extract_command(&out));
    a_full_disk_is_one_line_and_status_1("extract", &out, &extract_command(&out));
    let bin = d.join("samples.bin");
    a_full_disk_is_one_line_and_status_1("extract --bin", &bin, &extract_command(&bin));
}

#[test]
fn train_killed_or_out_of_space() {
    let d = dir("train");
    let samples = d.join("samples.csv");
    assert!(extract_command(&samples).status().unwrap().success());
    let out = d.join("model.rrf");
    killed_runs_leave_the_old_or_the_new_file("train", &out, &[&samples], || train_command(&samples, &out));
    a_full_disk_is_one_line_and_status_1("train", &out, &train_command(&samples, &out));
}

#[test]
fn render_killed_or_out_of_space() {
    let d = dir("render");
    let names = ["full.png", "full.exr", "full.pfm"];
    let all: Vec<PathBuf> = names.iter().map(|n| d.join(n)).collect();
    let keep: Vec<&Path> = all.iter().map(PathBuf::as_path).collect();
    for name in names {
        let out = d.join(name);
        killed_runs_leave_the_old_or_the_new_file(name, &out, &keep, || render_command(&out));
        a_full_disk_is_one_line_and_status_1(name, &out, &render_command(&out));
    }
}

/// With stderr itself on the full disk (redirected to a file), the error
/// line cannot be written; the exit status still says what happened, where
/// a failed `eprintln!` would have panicked (status 101).
#[test]
fn stderr_on_a_full_disk_keeps_the_exit_status() {
    let d = dir("stderr");
    let samples = d.join("samples.csv");
    assert!(extract_command(&samples).status().unwrap().success());
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "px,py\n1,2\n").unwrap();
    let err = d.join("err.txt");
    for (samples, status) in [(&bad, 2), (&samples, 1)] {
        let c = with_no_space(&train_command(samples, &d.join("m.rrf")));
        let line = c.get_args().nth(1).unwrap().to_string_lossy().into_owned();
        let o = Command::new("bash").args(["-c", &format!("{line} 2> '{}'", err.display())]).output().unwrap();
        assert_eq!(o.status.code(), Some(status), "{}", samples.display());
    }
}
