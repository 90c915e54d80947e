//! Reproduces the paper's Table 1 (C and D of Lagrange against spline seam
//! repair, for loops and connects) on the shared Bandai Namco clips, with
//! inertialization and the `auto` rule beside them. Prints Markdown.
//!
//! ```text
//! MOTIONSMITH_DATA=../shared/data cargo run --release --example table1
//! ```
//!
//! Loops: every walk, run and wave clip, one cycle extracted, looped with
//! the defaults (m = n = 3, i = j = 2), scored on two cycles across the
//! seam. Connects: the extracted cycles of the run, walk and wave clips of
//! the same style and take, joined in all six orders.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::cycle::{CycleOptions, extract_cycle};
use motionsmith::domain::edit::{
    ConnectOptions, LoopOptions, MethodScore, SeamMethod, SeamScores, connect, loop_clip,
};
use motionsmith::domain::interrupt::Never;

const METHODS: [SeamMethod; 4] = [
    SeamMethod::None,
    SeamMethod::Lagrange,
    SeamMethod::Spline,
    SeamMethod::Inertialization,
];

/// Running means of one group of edits.
#[derive(Default)]
struct Acc {
    edits: usize,
    /// Per method: (sum of C, clips with a C), sum of D, velocity jump, pose distance.
    c: BTreeMap<&'static str, (f64, usize)>,
    d: BTreeMap<&'static str, f64>,
    jump: BTreeMap<&'static str, f64>,
    pose: BTreeMap<&'static str, f64>,
    clamped: (f64, usize, f64),
    auto: BTreeMap<&'static str, usize>,
}

impl Acc {
    fn add(&mut self, scores: &SeamScores, clamped: &MethodScore, auto: SeamMethod) {
        self.edits += 1;
        for m in METHODS {
            let s = scores.get(m).expect("concrete method");
            if let Some(c) = s.c {
                let e = self.c.entry(m.name()).or_default();
                e.0 += c;
                e.1 += 1;
            }
            *self.d.entry(m.name()).or_default() += s.d;
            *self.jump.entry(m.name()).or_default() += s.max_velocity_jump;
            *self.pose.entry(m.name()).or_default() += s.pose_distance;
        }
        if let Some(c) = clamped.c {
            self.clamped.0 += c;
            self.clamped.1 += 1;
        }
        self.clamped.2 += clamped.d;
        *self.auto.entry(auto.name()).or_default() += 1;
    }

    fn c(&self, m: SeamMethod) -> String {
        match self.c.get(m.name()) {
            Some(&(sum, n)) if n > 0 => format!("{:.3}", sum / n as f64),
            _ => "-".into(),
        }
    }

    fn mean(&self, map: &BTreeMap<&'static str, f64>, m: SeamMethod) -> String {
        format!(
            "{:.3}",
            map.get(m.name()).copied().unwrap_or(0.0) / self.edits.max(1) as f64
        )
    }

    fn row(&self, name: &str) -> String {
        let mut cells = vec![name.to_string(), self.edits.to_string()];
        for m in METHODS {
            cells.push(self.c(m));
        }
        for m in METHODS {
            cells.push(self.mean(&self.d, m));
        }
        let n = self.edits.max(1) as f64;
        cells.push(if self.clamped.1 > 0 {
            format!("{:.3}", self.clamped.0 / self.clamped.1 as f64)
        } else {
            "-".into()
        });
        cells.push(format!("{:.3}", self.clamped.2 / n));
        let auto: Vec<String> = self.auto.iter().map(|(k, v)| format!("{k} {v}")).collect();
        cells.push(auto.join(", "));
        format!("| {} |", cells.join(" | "))
    }

    fn seam_row(&self, name: &str) -> String {
        let mut cells = vec![name.to_string()];
        for m in METHODS {
            cells.push(self.mean(&self.jump, m));
        }
        for m in METHODS {
            cells.push(self.mean(&self.pose, m));
        }
        format!("| {} |", cells.join(" | "))
    }
}

fn data_dir() -> PathBuf {
    let base = std::env::args()
        .nth(1)
        .or_else(|| std::env::var("MOTIONSMITH_DATA").ok())
        .unwrap_or_else(|| "../shared/data".into());
    Path::new(&base).join("bandai-namco-2")
}

/// The clips of one content folder with their extracted cycle, by file name.
fn cycles(dir: &Path, content: &str) -> BTreeMap<String, Bvh> {
    let mut out = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(dir.join(content)) else {
        eprintln!("cannot read {}", dir.join(content).display());
        return out;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        let clip = match bvh::parse_bytes(&bytes, &BvhLimits::default()) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{}: {e}", path.display());
                continue;
            }
        };
        match extract_cycle(&clip, &CycleOptions::default(), &Never) {
            Ok((cycle, _)) => {
                let name = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                out.insert(name, cycle);
            }
            Err(e) => eprintln!("{}: no cycle: {e}", path.display()),
        }
    }
    out
}

fn header(title: &str) {
    println!("\n### {title}\n");
    println!(
        "| group | edits | C none | C Lagrange | C spline | C inertialization | D none | D Lagrange | D spline | D inertialization | C clamped spline | D clamped spline | auto picked |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
}

fn seam_header() {
    println!(
        "\n| group | jump none | jump Lagrange | jump spline | jump inertialization | pose none | pose Lagrange | pose spline | pose inertialization |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
}

/// Per-group and overall loop results, the same for connects, and the m of
/// every connect.
type Measured = (Vec<(String, Acc)>, Acc, Vec<(String, Acc)>, Acc, Vec<usize>);

/// Runs every loop and connect with inertialization over `inert` frames.
fn measure(all: &[(&str, BTreeMap<String, Bvh>)], inert: usize) -> Measured {
    let lo = |clamped_spline| LoopOptions {
        clamped_spline,
        inertialization_frames: inert,
        ..LoopOptions::default()
    };
    let co = |clamped_spline| ConnectOptions {
        clamped_spline,
        inertialization_frames: inert,
        ..ConnectOptions::default()
    };
    let mut loops: Vec<(String, Acc)> = Vec::new();
    let mut loop_all = Acc::default();
    for (content, clips) in all {
        let mut acc = Acc::default();
        for cycle in clips.values() {
            if let (Ok((_, r)), Ok((_, rc))) =
                (loop_clip(cycle, &lo(false)), loop_clip(cycle, &lo(true)))
            {
                acc.add(&r.scores, &rc.scores.spline, r.method);
                loop_all.add(&r.scores, &rc.scores.spline, r.method);
            }
        }
        loops.push((content.to_string(), acc));
    }
    // Connects: the same style and take across contents.
    let key = |name: &str, content: &str| name.replacen(&format!("_{content}_"), "_", 1);
    let mut connects: Vec<(String, Acc)> = Vec::new();
    let mut connect_all = Acc::default();
    let mut ms = Vec::new();
    for (a, ca) in all {
        for (b, cb) in all {
            if a == b {
                continue;
            }
            let mut acc = Acc::default();
            for (name, first) in ca {
                let k = key(name, a);
                let Some(second) = cb.iter().find(|(n, _)| key(n, b) == k).map(|(_, c)| c) else {
                    continue;
                };
                if let (Ok((_, r)), Ok((_, rc))) = (
                    connect(first, second, &co(false)),
                    connect(first, second, &co(true)),
                ) {
                    ms.push(r.m);
                    acc.add(&r.scores, &rc.scores.spline, r.method);
                    connect_all.add(&r.scores, &rc.scores.spline, r.method);
                }
            }
            connects.push((format!("{a} -> {b}"), acc));
        }
    }
    (loops, loop_all, connects, connect_all, ms)
}

fn main() {
    let dir = data_dir();
    let contents = ["walk", "run", "wave-right-hand"];
    let all: Vec<(&str, BTreeMap<String, Bvh>)> =
        contents.iter().map(|c| (*c, cycles(&dir, c))).collect();
    let (loops, loop_all, connects, connect_all, ms) =
        measure(&all, motionsmith::domain::edit::INERTIALIZATION_FRAMES);

    println!(
        "## Table 1 on the shared clips (generated by `cargo run --release --example table1`)"
    );
    println!(
        "\nPaper (means over its clips): Loop C 1.877 (Lagrange) / 2.586 (spline), D 0.191 / 0.081; Connect C 0.383 / 0.394, D 0.468 / 0.087."
    );
    header(
        "Loop (one extracted cycle, m = n = 3, i = j = 2, scored on two cycles across the seam)",
    );
    for (name, acc) in &loops {
        println!("{}", acc.row(name));
    }
    println!("{}", loop_all.row("**all loops**"));
    header(
        "Connect (extracted cycles of the same style and take; m by correlation among the calm m from 3 to 30)",
    );
    for (name, acc) in &connects {
        println!("{}", acc.row(name));
    }
    println!("{}", connect_all.row("**all connects**"));
    let mean_m = ms.iter().sum::<usize>() as f64 / ms.len().max(1) as f64;
    println!("\nMean chosen m over the connects: {mean_m:.2} frames.");
    println!(
        "\n### Seam numbers: largest velocity jump (degrees/frame) and mean joint angle across the seam (degrees)"
    );
    seam_header();
    println!("{}", loop_all.seam_row("all loops"));
    println!("{}", connect_all.seam_row("all connects"));

    println!("\n### Inertialization window sweep (frames each side; 0 = m and n)\n");
    println!("| frames | loop C | loop D | loop jump | connect C | connect D | connect jump |");
    println!("|---|---|---|---|---|---|---|");
    for inert in [0, 5, 8, 12] {
        let (_, la, _, ca, _) = measure(&all, inert);
        let i = SeamMethod::Inertialization;
        println!(
            "| {inert} | {} | {} | {} | {} | {} | {} |",
            la.c(i),
            la.mean(&la.d, i),
            la.mean(&la.jump, i),
            ca.c(i),
            ca.mean(&ca.d, i),
            ca.mean(&ca.jump, i)
        );
    }
}
