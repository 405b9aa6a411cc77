//! The main job's numbers and `report.md`.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

use rrf::rrf_core::model::OutputEncoding;
use rrf::rrf_scene::{ExtractReport, TargetedReport};
use rrf::{PointLight, TrainReport};

use crate::{DemoConfig, LabError};

/// One held-out configuration's renders and numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOut {
    /// A name for files and the report (`light0`, `two_lights`, …).
    pub name: String,
    /// The lights.
    pub lights: Vec<PointLight>,
    /// Seconds of the RRF render (G-buffer, direct light, RRF).
    pub rrf_seconds: f64,
    /// Seconds of the RRF's indirect term alone (G-buffer and RRF).
    pub rrf_indirect_seconds: f64,
    /// Wall seconds of the path-traced references (indirect and direct),
    /// rendered beside training: longer than alone, and not a measure of a
    /// reference's cost (the error-against-time curves, timed alone, are).
    pub reference_seconds: f64,
    /// Relative L2 error of the RRF's indirect term against the reference.
    pub indirect_error: f64,
    /// Relative L2 error of the full RRF image (direct + RRF) against the
    /// full reference.
    pub full_error: f64,
    /// Relative noise of the indirect reference itself (from its two halves).
    pub reference_noise: f64,
    /// Relative L2 error of the RRF's indirect term against a box-filtered
    /// (anti-aliased) indirect reference: the model's error plus the edge
    /// aliasing of an image with one sample per pixel.
    pub box_indirect_error: f64,
    /// Relative noise of the box-filtered reference.
    pub box_reference_noise: f64,
    /// The paths per pixel of the pixel-centre and box-filtered references
    /// when both were stored ones ([`DemoConfig::stored_references`]),
    /// rendered once beforehand; `None` when this run rendered them.
    pub stored_reference: Option<(u32, u32)>,
    /// Covered pixels whose object had no model.
    pub missing_pixels: usize,
    /// The indirect error over each object of [`DemoReport::objects`]'s
    /// pixels alone, in that order.
    pub object_errors: Vec<f64>,
}

/// An object that covers at least [`OBJECT_SHARE`] of the held-out
/// images' measured pixels: the report gives its error on its own.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectShare {
    /// Object id.
    pub id: u32,
    /// Its name in the scene.
    pub name: String,
    /// Measured pixels (covered, not on an edge) that see it.
    pub pixels: usize,
}

/// The share of the measured pixels above which an object's own error is
/// reported (the 1 %).
pub const OBJECT_SHARE: f64 = 0.01;

/// One point of the path tracer's error-against-time curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Paths per pixel.
    pub spp: u32,
    /// Render seconds.
    pub seconds: f64,
    /// Relative L2 error against the converged reference.
    pub error: f64,
}

/// The path tracer's time to reach `error`, interpolated log-log between the
/// two curve points around it; `None` when the curve never gets that low.
#[must_use]
pub fn time_to_error(curve: &[CurvePoint], error: f64) -> Option<f64> {
    let first = curve.first()?;
    if first.error <= error {
        return Some(first.seconds);
    }
    curve.windows(2).find(|w| w[1].error <= error).map(|w| {
        let (a, b) = (w[0], w[1]);
        let f = (error.ln() - a.error.ln()) / (b.error.ln() - a.error.ln());
        (a.seconds.ln() + f * (b.seconds.ln() - a.seconds.ln())).exp()
    })
}

/// What the second extraction pass did ([`crate::Refine`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RefineReport {
    /// Samples of the first pass.
    pub first_samples: usize,
    /// Seconds of the first pass, of the pilot's training and of the
    /// second pass.
    pub first_seconds: f64,
    /// See [`RefineReport::first_seconds`].
    pub pilot_seconds: f64,
    /// See [`RefineReport::first_seconds`].
    pub second_seconds: f64,
    /// Leaves of the pilot.
    pub pilot_leaves: usize,
    /// The pilot's leaves, their errors and what each was given.
    pub targets: Vec<crate::RefineTarget>,
    /// What the second pass did.
    pub pass: rrf::rrf_scene::TargetedReport,
}

/// Everything the main job measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoReport {
    /// The configuration that ran.
    pub config: DemoConfig,
    /// Training samples extracted.
    pub samples: usize,
    /// What extraction did (misses, replaced positions).
    pub extract: ExtractReport,
    /// Seconds of extraction (both passes, and the pilot between them).
    pub extract_seconds: f64,
    /// The second extraction pass, when there was one.
    pub refine: Option<RefineReport>,
    /// The top-up of small objects ([`crate::ObjectMinimum`]), when there
    /// was one.
    pub top_up: Option<TopUpReport>,
    /// What training did, leaf by leaf.
    pub train: TrainReport,
    /// The held-out configurations.
    pub held_out: Vec<HeldOut>,
    /// The path tracer's error against time for the first held-out light
    /// (the plain tracer, the estimator checked against Mitsuba 3).
    pub curve: Vec<CurvePoint>,
    /// The same with light connections (the extraction's estimator, more
    /// efficient where lights are close to surfaces).
    pub curve_connected: Vec<CurvePoint>,
    /// Covered pixels left out of the metrics because their centre lies on
    /// an edge between two objects (`rrf_scene::edge_pixels`).
    pub edge_pixels: usize,
    /// Seconds of the whole run.
    pub wall_seconds: f64,
    /// Wall seconds of all references (indirect, direct and box-filtered),
    /// rendered one after the other beside training.
    pub references_seconds: f64,
    /// Wall seconds of training and the references beside it, together.
    pub train_and_references_seconds: f64,
    /// Seconds of the two error-against-time curves.
    pub curve_seconds: f64,
    /// The objects that cover at least [`OBJECT_SHARE`] of the measured
    /// pixels, most pixels first.
    pub objects: Vec<ObjectShare>,
    /// All measured pixels.
    pub measured_pixels: usize,
}

/// The smaller of two equal-error speed-ups `a` and `b`; one that is
/// `None` (its curve never reached the error) is known only to exceed its
/// `bound` (its curve's last time over the RRF's), so the other is the
/// smaller only when it is at most that bound; otherwise, `None`.
fn faster(a: Option<f64>, a_bound: f64, b: Option<f64>, b_bound: f64) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (Some(a), None) => (a <= b_bound).then_some(a),
        (None, Some(b)) => (b <= a_bound).then_some(b),
        (None, None) => None,
    }
}

impl HeldOut {
    /// The indirect error with the reference's own noise taken out in
    /// quadrature (`√max(0, e² − noise²)`): the model's error apart from the
    /// reference's.
    #[must_use]
    pub fn indirect_signal_error(&self) -> f64 {
        rrf::rrf_kdtree::signal_error(self.indirect_error, self.reference_noise)
    }
}

/// What the top-up of small objects did ([`crate::ObjectMinimum`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TopUpReport {
    /// The targeted pass, one quota per object.
    pub pass: TargetedReport,
    /// The samples each object was short of the minimum.
    pub quotas: Vec<usize>,
    /// Seconds of the pass.
    pub seconds: f64,
}

impl DemoReport {
    /// The mean of the held-out indirect errors.
    #[must_use]
    pub fn mean_indirect_error(&self) -> f64 {
        self.held_out.iter().map(|h| h.indirect_error).sum::<f64>() / self.held_out.len().max(1) as f64
    }

    /// The largest held-out indirect error.
    #[must_use]
    pub fn max_indirect_error(&self) -> f64 {
        self.held_out.iter().map(|h| h.indirect_error).fold(0.0, f64::max)
    }

    /// The path tracer's time to reach the RRF's indirect error on the first
    /// held-out light, divided by the RRF's time, against the faster of the
    /// two tracers (plain and with light connections) at that error: `None`
    /// when neither curve gets that low.
    #[must_use]
    pub fn equal_error_speedup(&self) -> Option<f64> {
        let (plain, connected) = self.equal_error_speedups();
        faster(plain, self.speedup_bound(&self.curve)?, connected, self.speedup_bound(&self.curve_connected)?)
    }

    /// What a curve that never reaches the RRF's error says of its
    /// speed-up: more than its last time over the RRF's.
    fn speedup_bound(&self, curve: &[CurvePoint]) -> Option<f64> {
        let first = self.held_out.first()?;
        Some(curve.last().map_or(0.0, |p| p.seconds) / first.rrf_indirect_seconds)
    }

    /// The equal-error speed-ups against the plain path tracer and against
    /// the one with light connections, each `None` when its curve does not
    /// reach the RRF's error.
    #[must_use]
    pub fn equal_error_speedups(&self) -> (Option<f64>, Option<f64>) {
        let Some(first) = self.held_out.first() else { return (None, None) };
        let speedup =
            |curve: &[CurvePoint]| time_to_error(curve, first.indirect_error).map(|t| t / first.rrf_indirect_seconds);
        (speedup(&self.curve), speedup(&self.curve_connected))
    }

    /// The report as Markdown.
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        let t = &self.train;
        let _ = writeln!(s, "# RRF main job: {} ({} preset, seed {})\n", c.scene.display(), c.name, c.seed);
        let _ = writeln!(
            s,
            "Whole run: {:.0} s. Held-out renders {}×{} through the scene's camera (outside the training camera region); \
             lights of intensity {:?} at positions not in the training design.\n",
            self.wall_seconds,
            c.size.0,
            c.size.1,
            c.intensity.to_array()
        );
        let _ = writeln!(s, "## Model\n");
        let _ = writeln!(s, "| quantity | value |\n| --- | --- |");
        let rows = [
            (
                "training samples",
                format!(
                    "{} ({} configurations × {} directions, {} paths each; {} directions missed, {} cameras and {} lights inside geometry replaced)",
                    self.samples,
                    c.configs,
                    c.dirs,
                    c.extract_spp,
                    self.extract.misses,
                    self.extract.replaced_cameras,
                    self.extract.replaced_lights
                ),
            ),
            (
                "small objects topped up (samples per object at least, `ObjectMinimum`)",
                match (&self.top_up, &c.object_minimum) {
                    (Some(t), Some(m)) => format!(
                        "{} samples in {:.1} s (part of the extraction time) for {} objects below {}, {} configurations drawn; {} objects still below it (too rarely visible)",
                        t.pass.samples(),
                        t.seconds,
                        t.quotas.iter().filter(|&&q| q > 0).count(),
                        m.samples,
                        t.pass.configurations,
                        t.pass.filled.iter().zip(&t.quotas).filter(|(f, q)| f < q).count()
                    ),
                    _ => "none".into(),
                },
            ),
            (
                "extraction time",
                match &self.refine {
                    None => format!("{:.1} s", self.extract_seconds),
                    Some(r) => format!(
                        "{:.1} s: first pass {:.1} s ({} samples), pilot model {:.1} s ({} leaves), second pass {:.1} s ({} samples where the pilot's validation errors are, {} configurations drawn)",
                        self.extract_seconds,
                        r.first_seconds,
                        r.first_samples,
                        r.pilot_seconds,
                        r.pilot_leaves,
                        r.second_seconds,
                        r.pass.samples(),
                        r.pass.configurations
                    ),
                },
            ),
            ("training time", format!("{:.1} s ({} nodes fitted)", t.wall_seconds, t.nodes_fitted)),
            (
                "held-out references (beside training), training and references together, error curves",
                format!(
                    "{:.1} s, {:.1} s, {:.1} s",
                    self.references_seconds, self.train_and_references_seconds, self.curve_seconds
                ),
            ),
            ("objects / leaves", format!("{} / {}", t.objects, t.leaf_count())),
            (
                "objects too small for a network (each one leaf predicting the mean of its targets)",
                if t.constant_objects.is_empty() {
                    "none".to_owned()
                } else {
                    let list: Vec<String> =
                        t.constant_objects.iter().map(|(o, n)| format!("{o} ({n} samples)")).collect();
                    list.join(", ")
                },
            ),
            (
                "leaves below the error threshold",
                format!(
                    "{} of {} (threshold {:.0} % on the errors less their targets' noise floor; {} leaves at the \
                     noise floor: validation error within 1.25× of it)",
                    t.converged_leaves(),
                    t.leaf_count(),
                    100.0 * t.error_threshold,
                    t.leaves.iter().filter(|l| l.at_noise_floor()).count()
                ),
            ),
            (
                "nodes split without a fit",
                match (c.train.split_unfitted_above, t.converged_leaves()) {
                    (None, _) => "none (every node fitted)".to_owned(),
                    (Some(f), 0) => format!(
                        "those above {f}× the minimum leaf size; no leaf reached the threshold, and nodes that large \
                         (more input space for the same network) are not expected to: the model of fitting every \
                         node"
                    ),
                    (Some(f), k) => format!(
                        "those above {f}× the minimum leaf size; {k} leaves reached the threshold, so larger nodes \
                         might have too: set `split_unfitted_above` to `None` to fit every node"
                    ),
                },
            ),
            ("weights", t.weights.to_string()),
            ("model file", format!("{} bytes (`model.rrf`)", t.model_bytes)),
            (
                "network",
                format!(
                    "{} hidden, tanh{}; inputs per leaf after dropping constant columns{}",
                    if c.train.leaf.ensemble() > 1 {
                        let wide: Vec<usize> =
                            c.train.leaf.hidden().iter().map(|h| h * c.train.leaf.ensemble()).collect();
                        format!(
                            "{} networks of {:?} averaged per leaf (stored as one {wide:?} network)",
                            c.train.leaf.ensemble(),
                            c.train.leaf.hidden()
                        )
                    } else {
                        format!("{:?}", c.train.leaf.hidden())
                    },
                    match c.train.leaf.output_encoding() {
                        OutputEncoding::Sqrt =>
                            ", fitted to the square root of the radiance (the model squares its outputs)",
                        OutputEncoding::Cbrt =>
                            ", fitted to the cube root of the radiance (the model cubes its outputs)",
                        _ => ", fitted to the radiance",
                    },
                    if t.ignored_view { " and the view direction (Lambertian scene)" } else { "" }
                ),
            ),
        ];
        for (k, v) in rows {
            let _ = writeln!(s, "| {k} | {v} |");
        }
        let (tr, va): (Vec<f64>, Vec<f64>) = t.leaves.iter().map(|l| (l.train_error, l.validation_error)).unzip();
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
        };
        let floors: Vec<f64> = t.leaves.iter().filter_map(|l| l.validation_noise).collect();
        let _ = writeln!(
            s,
            "\nPer leaf (`leaves.csv`, and the table below): median training error {:.1} %, median validation error \
             {:.1} % against the extracted targets (held out as `rrf_train::mlp::Holdout::Auto` chooses). Those \
             targets are {}-path estimates and carry their own noise: the median noise floor (the error \
             a perfect model would show against them) is {:.1} %. The held-out renders below compare with converged \
             references.\n",
            100.0 * median(tr),
            100.0 * median(va),
            c.extract_spp,
            100.0 * median(floors)
        );
        let _ = writeln!(
            s,
            "| object | leaf | depth | samples | validation lights | train error | validation error | noise floor | \
             model's part | limited by | stop |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
        );
        for l in &t.leaves {
            let floor = l.validation_noise.map_or("–".to_owned(), |f| format!("{:.1} %", 100.0 * f));
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.1} % | {:.1} % | {floor} | {:.1} % | {} | {}{} |",
                l.object,
                l.leaf,
                l.depth,
                l.samples,
                l.validation_lights,
                100.0 * l.train_error,
                100.0 * l.validation_error,
                100.0 * l.validation_signal_error(),
                if l.at_noise_floor() { "data" } else { "model" },
                l.stop.name(),
                if l.budget_cut { ", cut by the time budget" } else { "" }
            );
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "## Held-out configurations\n");
        let _ = writeln!(
            s,
            "| configuration | lights | RRF render (s) | RRF indirect only (s) | reference render beside training (s; 0 when read from the stored ones) | indirect error | reference noise | indirect error, reference noise removed | full-image error | indirect error, box-filtered reference (noise) |"
        );
        let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        for h in &self.held_out {
            let lights: Vec<String> = h.lights.iter().map(|l| format!("{:?}", l.position.to_array())).collect();
            let _ = writeln!(
                s,
                "| {} | {} | {:.4} | {:.4} | {:.1} | {:.1} % | {:.1} % | {:.1} % | {:.1} % | {:.1} % ({:.1} %) |",
                h.name,
                lights.join(" + "),
                h.rrf_seconds,
                h.rrf_indirect_seconds,
                h.reference_seconds,
                100.0 * h.indirect_error,
                100.0 * h.reference_noise,
                100.0 * h.indirect_signal_error(),
                100.0 * h.full_error,
                100.0 * h.box_indirect_error,
                100.0 * h.box_reference_noise
            );
        }
        let _ = writeln!(
            s,
            "\nErrors are relative L2 over the pixels that see geometry ({} pixels whose centre lies on an edge \
             between two objects left out: a path started exactly there loses the directions that leave through \
             the other surface, so a pixel-centre reference is wrong there), against references of {} \
             (mean of two independent halves; \"reference noise\" is that mean's own relative noise, which the \
             measured errors include; the column after it takes it out in quadrature, √(e² − noise²), since the \
             reference's noise is independent of the model's error). Mean indirect error {:.1} %, largest {:.1} %. The references' paths start at the pixel centres, where the RRF render \
             evaluates direct light and the model, so they converge to what the RRF render approximates. The last \
             column compares the RRF's indirect term with a box-filtered reference of a quarter as many paths instead \
             (paths start anywhere in their pixel: the anti-aliased image), which adds the edge aliasing of an image of one sample per \
             pixel to the model's error. The path tracer's curve below starts its paths at the pixel centres too. \
             `two_lights` is rendered by linearity, `Σ_k I_k Φ(…, l_k, …)`, against a \
             path-traced reference with both lights. Images: `*_rrf_full.png`, `*_reference_full.png`, \
             `*_rrf_indirect.png`, `*_reference_indirect.png` (each pair shown with one exposure), `*_indirect_error.png` \
             (per-pixel relative error, blue 0 → red ≥ 50 %); EXR files hold the linear values.\n",
            self.edge_pixels,
            self.reference_paths(),
            100.0 * self.mean_indirect_error(),
            100.0 * self.max_indirect_error()
        );
        self.object_table(&mut s);
        let _ = writeln!(s, "## Error against run time\n");
        let _ = writeln!(s, "![error against time](error_vs_time.svg)\n");
        let _ = writeln!(
            s,
            "| path tracer spp | seconds | indirect error | with light connections: seconds | indirect error |\n\
             | --- | --- | --- | --- | --- |"
        );
        for (k, p) in self.curve.iter().enumerate() {
            let (t, e) = self
                .curve_connected
                .get(k)
                .map_or(("".into(), "".into()), |q| (format!("{:.3}", q.seconds), format!("{:.1} %", 100.0 * q.error)));
            let _ = writeln!(s, "| {} | {:.3} | {:.1} % | {t} | {e} |", p.spp, p.seconds, 100.0 * p.error);
        }
        if let Some(first) = self.held_out.first() {
            let _ = writeln!(
                s,
                "\nRRF ({}): {:.4} s at {:.1} % indirect error. The plain path tracer is the estimator checked against \
                 Mitsuba 3's `path`; light connections (the extraction's estimator) trade 1.5–1.75× the time per path \
                 (on the Cornell box's training design) for less variance.",
                first.name,
                first.rrf_indirect_seconds,
                100.0 * first.indirect_error
            );
            let (plain, connected) = self.equal_error_speedups();
            for (name, x, curve) in [
                ("plain path tracer", plain, &self.curve),
                ("path tracer with light connections", connected, &self.curve_connected),
            ] {
                let _ = match x {
                    Some(x) => writeln!(s, "- equal-error speed-up over the {name}: {x:.0}×"),
                    None => writeln!(
                        s,
                        "- the {name} did not reach the RRF's error within {} spp: speed-up more than {:.0}×",
                        c.curve_max_spp,
                        self.speedup_bound(curve).unwrap_or(0.0)
                    ),
                };
            }
            if let Some(x) = self.equal_error_speedup() {
                let _ = writeln!(s, "\n**Equal-error speed-up of the RRF over the faster path tracer: {x:.0}×.**");
            }
        }
        self.refine_table(&mut s);
        let _ = writeln!(s, "\n## Training trace\n\n![training trace](training_trace.svg)\n");
        let _ = writeln!(
            s,
            "Validation error (RMSE of the normalised outputs) of every leaf's Levenberg-Marquardt fit against its \
             training seconds."
        );
        s
    }

    /// How many paths the references have, and whether they were stored.
    fn reference_paths(&self) -> String {
        let stored: Vec<(u32, u32)> = self.held_out.iter().filter_map(|h| h.stored_reference).collect();
        match stored.first() {
            Some(&(spp, box_spp)) if stored.len() == self.held_out.len() && stored.iter().all(|s| *s == (spp, box_spp)) => {
                format!(
                    "{spp} paths per pixel (the box-filtered ones {box_spp}), stored beside the scene (rendered once by \
                     `cargo run --release -p rrf-lab --example references`, fixed seeds; this run read them)"
                )
            }
            _ if !stored.is_empty() => "paths per pixel as the stored references beside the scene say (some of them were stored, some rendered by this run)".to_owned(),
            _ => format!("{} paths per pixel, rendered by this run", self.config.reference_spp),
        }
    }

    /// The second extraction pass: each pilot leaf given samples, its
    /// error and what it got.
    fn refine_table(&self, s: &mut String) {
        let Some(r) = &self.refine else { return };
        let _ = writeln!(s, "\n## Samples where the error is\n");
        let _ = writeln!(
            s,
            "A pilot model ({} leaves, {:.1} s) on the first pass's {} samples; the second pass added {} samples, \
             each leaf's share in proportion to its samples × its validation error (less its noise floor) squared, \
             drawing {} configurations. Leaves by share:\n",
            r.pilot_leaves,
            r.pilot_seconds,
            r.first_samples,
            r.pass.samples(),
            r.pass.configurations
        );
        let _ = writeln!(s, "| object | pilot leaf | pilot error | samples | added |\n| --- | --- | --- | --- | --- |");
        let mut order: Vec<(usize, &crate::RefineTarget)> = r.targets.iter().enumerate().collect();
        order.sort_by(|a, b| b.1.quota.cmp(&a.1.quota).then(a.0.cmp(&b.0)));
        for (k, t) in order {
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} % | {} | {} |",
                t.object,
                t.leaf,
                100.0 * t.error,
                t.samples,
                r.pass.filled.get(k).copied().unwrap_or(0)
            );
        }
    }

    /// "Where the error sits": each object of [`DemoReport::objects`], its
    /// share of the pixels, its leaves and its error in every held-out
    /// configuration.
    fn object_table(&self, s: &mut String) {
        if self.objects.is_empty() {
            return;
        }
        let _ = writeln!(s, "### Where the error sits\n");
        let _ = writeln!(
            s,
            "Objects that cover at least {:.0} % of the {} measured pixels, with each one's indirect error over its own pixels:\n",
            100.0 * OBJECT_SHARE,
            self.measured_pixels
        );
        let names: Vec<&str> = self.held_out.iter().map(|h| h.name.as_str()).collect();
        let _ = writeln!(s, "| object | pixels | leaves | {} |", names.join(" | "));
        let _ = writeln!(s, "| --- | --- | --- |{}", " --- |".repeat(names.len()));
        for (k, o) in self.objects.iter().enumerate() {
            let leaves = self.train.leaves.iter().filter(|l| l.object == o.id).count();
            let constant = self.train.constant_objects.iter().any(|(c, _)| *c == o.id);
            let errors: Vec<String> = self
                .held_out
                .iter()
                .map(|h| h.object_errors.get(k).map_or("–".into(), |e| format!("{:.1} %", 100.0 * e)))
                .collect();
            let _ = writeln!(
                s,
                "| {} ({}) | {:.1} % | {}{} | {} |",
                o.name,
                o.id,
                100.0 * o.pixels as f64 / self.measured_pixels.max(1) as f64,
                leaves,
                if constant { " (its mean)" } else { "" },
                errors.join(" | ")
            );
        }
        let _ = writeln!(s);
    }

    /// Writes `report.md` atomically.
    ///
    /// # Errors
    /// [`LabError::Core`] naming the path.
    pub fn write_markdown(&self, path: &Path) -> Result<(), LabError> {
        let text = self.markdown();
        rrf::rrf_core::format::write_atomically(path, |f| -> io::Result<()> { f.write_all(text.as_bytes()) })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_to_error_interpolates_log_log() {
        let curve = [
            CurvePoint { spp: 1, seconds: 1.0, error: 0.4 },
            CurvePoint { spp: 4, seconds: 4.0, error: 0.2 },
            CurvePoint { spp: 16, seconds: 16.0, error: 0.1 },
        ];
        // Error ∝ t^(-1/2): 0.1414 is reached at t = 8.
        let t = time_to_error(&curve, 0.2f64 / 2f64.sqrt()).unwrap();
        assert!((t - 8.0).abs() < 1e-9, "{t}");
        assert_eq!(time_to_error(&curve, 0.5), Some(1.0));
        assert_eq!(time_to_error(&curve, 0.05), None);
        assert_eq!(time_to_error(&[], 0.1), None);
    }

    #[test]
    fn the_faster_tracer_is_known_only_when_both_curves_decide_it() {
        assert_eq!(faster(Some(800.0), 0.0, Some(1000.0), 0.0), Some(800.0));
        assert_eq!(faster(Some(1000.0), 0.0, Some(800.0), 0.0), Some(800.0));
        // The connected curve never got there: it needs more than 900×.
        assert_eq!(faster(Some(800.0), 0.0, None, 900.0), Some(800.0));
        assert_eq!(faster(Some(1000.0), 0.0, None, 900.0), None);
        assert_eq!(faster(None, 900.0, Some(700.0), 0.0), Some(700.0));
        assert_eq!(faster(None, 900.0, None, 900.0), None);
    }
}
