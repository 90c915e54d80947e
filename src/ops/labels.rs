//! Labels of training clips read from files: the table format (CSV like
//! `bandai-namco-2/labels.csv`, or JSON `{file: {attribute: group}}`) and
//! where a folder's table is found. Used by `motionsmith analyze` and by
//! the service's `--preload`, so both label a folder the same way.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use super::problem::Problem;
use crate::domain::gait;

/// File name of a folder's labels table.
pub const LABELS_FILE: &str = "labels.csv";

/// Attribute groups by clip key (`file -> attribute -> group`).
pub type LabelTable = BTreeMap<String, BTreeMap<String, String>>;

/// Parses a labels table: JSON when it starts with `{`, CSV otherwise. A
/// malformed table is a 400 naming the `labels` field.
pub fn parse_table(text: &str) -> Result<LabelTable, Problem> {
    if text.trim_start().starts_with('{') {
        serde_json::from_str(text)
            .map_err(|e| Problem::bad_request(format!("labels JSON: {e}")).in_field("labels"))
    } else {
        gait::parse_labels_csv(text)
            .map_err(|e| Problem::bad_request(format!("labels CSV: {e}")).in_field("labels"))
    }
}

/// The labels table of the clips in `folder`: its `labels.csv`, else the
/// one in its parent (the Bandai Namco layout keeps one table above the
/// `walk/`, `run/`, ... folders). `None` when neither exists.
pub fn find_for_folder(folder: &Path) -> Option<PathBuf> {
    let here = folder.join(LABELS_FILE);
    if here.is_file() {
        return Some(here);
    }
    let parent = folder.parent()?;
    // `Path::parent` of a relative single segment is ``: the working folder.
    let above = if parent.as_os_str().is_empty() {
        Path::new(".").join(LABELS_FILE)
    } else {
        parent.join(LABELS_FILE)
    };
    above.is_file().then_some(above)
}

/// The `.bvh` files directly inside `folder` (any case of the extension),
/// in name order: the clips a folder of training clips holds.
pub fn clips_in_folder(folder: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut clips: Vec<PathBuf> = std::fs::read_dir(folder)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")))
        .collect();
    clips.sort();
    Ok(clips)
}

/// The row of `table` (read from `table_file`) for the clip at
/// `clip_path`: the row keyed by the clip's path relative to the table's
/// folder (`walk/x.bvh`), else the row whose file name is the clip's.
pub fn row_for<'a>(
    table: &'a LabelTable,
    table_file: &Path,
    clip_path: &Path,
) -> Option<&'a BTreeMap<String, String>> {
    let relative = table_file
        .parent()
        .and_then(|dir| clip_path.strip_prefix(dir).ok())
        .map(slash_path);
    relative
        .and_then(|key| table.get(&key))
        .or_else(|| gait::labels_for(table, &file_name(clip_path)))
}

/// A clip's name as a multipart upload names it: its file name.
pub fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// `path` with `/` between its segments, as the tables write keys.
fn slash_path(path: &Path) -> String {
    path.components()
        .filter_map(|c| match c {
            Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("motionsmith-labels-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("walk")).expect("scratch folder");
        dir
    }

    #[test]
    fn a_folder_uses_its_own_table_else_its_parents() {
        let dir = scratch("find");
        assert_eq!(find_for_folder(&dir.join("walk")), None);
        std::fs::write(dir.join(LABELS_FILE), "file,age\n").expect("write");
        assert_eq!(
            find_for_folder(&dir.join("walk")),
            Some(dir.join(LABELS_FILE))
        );
        std::fs::write(dir.join("walk").join(LABELS_FILE), "file,age\n").expect("write");
        assert_eq!(
            find_for_folder(&dir.join("walk")),
            Some(dir.join("walk").join(LABELS_FILE))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn rows_match_by_relative_path_first_then_file_name() {
        let table =
            parse_table("file,age\nrun/a.bvh,young\nwalk/a.bvh,old\nb.bvh,mid\n").expect("parses");
        let labels = Path::new("/data/labels.csv");
        let row = |p: &str| row_for(&table, labels, Path::new(p)).map(|r| r["age"].clone());
        assert_eq!(row("/data/walk/a.bvh").as_deref(), Some("old"));
        assert_eq!(row("/data/run/a.bvh").as_deref(), Some("young"));
        assert_eq!(row("/elsewhere/b.bvh").as_deref(), Some("mid"));
        assert_eq!(row("/data/walk/c.bvh"), None);
    }

    #[test]
    fn a_bad_table_names_the_labels_field() {
        let e = parse_table("{\"a\": 1}").expect_err("not a table");
        assert_eq!(e.field.as_deref(), Some("labels"));
        assert!(e.detail.starts_with("labels: labels JSON"), "{}", e.detail);
    }
}
