//! The shared Bandai Namco clips: `$MOTIONSMITH_DATA/bandai-namco-2`, with
//! `walk/`, `run/`, `wave-right-hand/` and `labels.csv`. Tests that need
//! them skip (and pass) when the variable is unset.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use motionsmith::domain::bvh::{self, BvhLimits};
use motionsmith::domain::gait::{self, FeatureParams, GaitModel, TrainingClip, TrainingOptions};
use motionsmith::domain::interrupt::Never;

/// The data set's folder, or `None` with a skip note when
/// `MOTIONSMITH_DATA` is unset.
pub fn data_dir() -> Option<PathBuf> {
    match std::env::var_os("MOTIONSMITH_DATA") {
        Some(dir) => Some(PathBuf::from(dir).join("bandai-namco-2")),
        None => {
            eprintln!("skipped: MOTIONSMITH_DATA not set");
            None
        }
    }
}

/// The `.bvh` files of `dir`, sorted by name.
pub fn clips_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    files
}

/// The last component of `path` as text.
pub fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// One real walk: file name, BVH text and labels.
pub struct LabelledWalk {
    pub name: String,
    pub text: String,
    pub labels: BTreeMap<String, String>,
}

/// The walks of `root/walk` in file order, with their labels from
/// `root/labels.csv` (without `content`, which is `walk` for all of them).
pub fn labelled_walks(root: &Path) -> Vec<LabelledWalk> {
    let table = std::fs::read_to_string(root.join("labels.csv")).expect("labels.csv");
    let table = gait::parse_labels_csv(&table).expect("labels parse");
    clips_in(&root.join("walk"))
        .iter()
        .map(|path| {
            let name = file_name(path);
            let mut labels = gait::labels_for(&table, &name).cloned().unwrap_or_default();
            labels.remove("content");
            LabelledWalk {
                text: std::fs::read_to_string(path).expect("readable walk"),
                name,
                labels,
            }
        })
        .collect()
}

/// The walks as training clips (named `walk/<file>`), in file order.
pub fn training_walks(root: &Path) -> Vec<TrainingClip> {
    labelled_walks(root)
        .into_iter()
        .map(|w| TrainingClip {
            name: format!("walk/{}", w.name),
            bvh: bvh::parse(&w.text, &BvhLimits::default()).expect("walk parses"),
            labels: w.labels,
        })
        .collect()
}

/// A model of `clips` with the default options.
pub fn train_default(clips: &[TrainingClip]) -> GaitModel {
    gait::train(
        clips,
        &TrainingOptions::default(),
        &FeatureParams::default(),
        &Never,
    )
    .expect("train")
}

/// The walks and the model trained on all of them with default options,
/// trained once per test binary (training 175 walks is the slow part).
pub fn walks_model(root: &Path) -> &'static (Vec<TrainingClip>, GaitModel) {
    static MODEL: OnceLock<(Vec<TrainingClip>, GaitModel)> = OnceLock::new();
    MODEL.get_or_init(|| {
        let clips = training_walks(root);
        let model = train_default(&clips);
        (clips, model)
    })
}

/// The six +3 SD emphasis directions the ground-contact tests try: each
/// group of gender and of age, and high and low energy.
pub const EMPHASIS_DIRECTIONS: [(&str, &str); 6] = [
    ("gender", "female"),
    ("gender", "male"),
    ("age", "old"),
    ("age", "young"),
    ("energy", "high"),
    ("energy", "low"),
];

/// The seven styles of the Bandai Namco data set 2, in name order.
pub const STYLES: [&str; 7] = [
    "active",
    "elderly",
    "exhausted",
    "feminine",
    "masculine",
    "normal",
    "youthful",
];

/// The first clip of `content` (`walk`, `run`, `wave-right-hand`) in
/// `style`.
pub fn style_path(root: &Path, content: &str, style: &str) -> PathBuf {
    root.join(content)
        .join(format!("dataset-2_{content}_{style}_001.bvh"))
}
