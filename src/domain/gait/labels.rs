//! Labels of training clips: the labels table (CSV as in
//! `../shared/data/bandai-namco-2/labels.csv`), finding a clip's row, and
//! one label column per attribute for the feature analysis.

use std::collections::BTreeMap;

use super::features::LabelColumn;
use super::model::TrainingClip;

/// One label column per attribute that any clip carries, attributes sorted.
pub fn label_columns(clips: &[TrainingClip]) -> Vec<LabelColumn> {
    let mut attributes: Vec<&String> = clips.iter().flat_map(|c| c.labels.keys()).collect();
    attributes.sort();
    attributes.dedup();
    attributes
        .into_iter()
        .map(|a| LabelColumn {
            attribute: a.clone(),
            values: clips
                .iter()
                .map(|c| c.labels.get(a).filter(|v| !v.is_empty()).cloned())
                .collect(),
        })
        .collect()
}

/// Why a labels table could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LabelsError {
    #[error("the labels table is empty")]
    Empty,
    #[error("line {line}: {found} fields, the header has {expected}")]
    FieldCount {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}: quoted fields are not supported")]
    Quoted { line: usize },
}

/// Reads a labels table in CSV (a header row; the first column names the
/// file, the others are attributes; empty cells mean "not labelled"), as
/// `../shared/data/bandai-namco-2/labels.csv`. Keys are the first column as
/// written.
pub fn parse_labels_csv(
    text: &str,
) -> Result<BTreeMap<String, BTreeMap<String, String>>, LabelsError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or(LabelsError::Empty)?;
    let split = |line: usize, l: &str| -> Result<Vec<String>, LabelsError> {
        if l.contains('"') {
            return Err(LabelsError::Quoted { line });
        }
        Ok(l.split(',').map(|f| f.trim().to_string()).collect())
    };
    let names = split(1, header)?;
    let mut out = BTreeMap::new();
    for (line, l) in lines {
        let fields = split(line, l)?;
        if fields.len() != names.len() {
            return Err(LabelsError::FieldCount {
                line,
                expected: names.len(),
                found: fields.len(),
            });
        }
        let labels = names[1..]
            .iter()
            .zip(&fields[1..])
            .filter(|(_, v)| !v.is_empty())
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        out.insert(fields[0].clone(), labels);
    }
    Ok(out)
}

/// The labels of a clip named `name`: an exact key, else the key whose last
/// path segment equals the name's last segment.
pub fn labels_for<'a>(
    table: &'a BTreeMap<String, BTreeMap<String, String>>,
    name: &str,
) -> Option<&'a BTreeMap<String, String>> {
    let base = |s: &str| s.rsplit(['/', '\\']).next().unwrap_or(s).to_string();
    table.get(name).or_else(|| {
        table
            .iter()
            .find(|(k, _)| base(k) == base(name))
            .map(|(_, v)| v)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_csv_is_read_by_file_name() {
        let table = parse_labels_csv(
            "file,style,gender\r\nwalk/a.bvh,feminine,female\nwalk/b.bvh,normal,\n",
        )
        .expect("csv");
        assert_eq!(table["walk/a.bvh"]["gender"], "female");
        assert!(!table["walk/b.bvh"].contains_key("gender"));
        assert_eq!(
            labels_for(&table, "a.bvh").expect("by base name")["style"],
            "feminine"
        );
        assert!(matches!(
            parse_labels_csv("file,x\na,b,c\n"),
            Err(LabelsError::FieldCount {
                line: 2,
                expected: 2,
                found: 3
            })
        ));
        assert_eq!(parse_labels_csv(""), Err(LabelsError::Empty));
    }
}
