//! A TOML document's numeric leaves: where they are, and the document with one of them set.

use std::fmt;

use crate::values::Number;

/// One step down a document: a table's key or an array's index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// A leaf's place in a document: table keys and array indices from the top.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LeafPath(pub Vec<Step>);

impl LeafPath {
    /// The path down the tables `keys` (a field a file may leave out, such as a robot override).
    pub fn of_keys(keys: &[&str]) -> LeafPath {
        LeafPath(keys.iter().map(|k| Step::Key(k.to_string())).collect())
    }

    /// The top-level key the leaf is under (its section).
    pub fn first_key(&self) -> Option<&str> {
        match self.0.first() {
            Some(Step::Key(k)) => Some(k),
            _ => None,
        }
    }

    /// The last table key of the path: the key a file's line shows (an array's elements are
    /// on its key's line).
    pub fn last_key(&self) -> String {
        self.keys().last().unwrap_or_default().to_string()
    }

    /// The table keys joined, `section.key` (an array's elements are named by its key): the
    /// field as a message names it.
    pub fn table_keys(&self) -> String {
        self.keys().collect::<Vec<_>>().join(".")
    }

    fn keys(&self) -> impl DoubleEndedIterator<Item = &str> {
        self.0.iter().filter_map(|s| match s {
            Step::Key(k) => Some(k.as_str()),
            Step::Index(_) => None,
        })
    }
}

/// Dotted, with indices in brackets: `fuzzy.correction_gains[1]`.
impl fmt::Display for LeafPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, s) in self.0.iter().enumerate() {
            match s {
                Step::Key(k) if n == 0 => write!(f, "{k}")?,
                Step::Key(k) => write!(f, ".{k}")?,
                Step::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

/// A numeric leaf and the number it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf {
    pub path: LeafPath,
    pub value: Number,
}

/// Every numeric leaf of `doc` (integers and floats), in tables and arrays, in document order.
pub fn numeric_leaves(doc: &toml::Value) -> Vec<Leaf> {
    fn walk(v: &toml::Value, path: &mut Vec<Step>, out: &mut Vec<Leaf>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    path.push(Step::Key(k.clone()));
                    walk(x, path, out);
                    path.pop();
                }
            }
            toml::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    path.push(Step::Index(i));
                    walk(x, path, out);
                    path.pop();
                }
            }
            other => {
                if let Some(value) = Number::of(other) {
                    out.push(Leaf {
                        path: LeafPath(path.clone()),
                        value,
                    });
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(doc, &mut Vec::new(), &mut out);
    out
}

/// The value at `path` in `doc`, if there is one.
pub fn leaf_at<'a>(doc: &'a toml::Value, path: &LeafPath) -> Option<&'a toml::Value> {
    path.0.iter().try_fold(doc, |v, s| match s {
        Step::Key(k) => v.get(k.as_str()),
        Step::Index(i) => v.get(*i),
    })
}

/// Sets the leaf at `path` in `doc` to `value`, making the tables on the way that the
/// document leaves out (a field a file may omit is probed too).
///
/// Panics if the path runs through a value that is neither a table nor an array, or past
/// an array's end: the path is not one of the document's.
pub fn set_leaf(doc: &mut toml::Value, path: &LeafPath, value: toml::Value) {
    let slot = path.0.iter().fold(doc, |v, s| match (s, v) {
        (Step::Key(k), toml::Value::Table(t)) => t
            .entry(k.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new())),
        (Step::Index(i), toml::Value::Array(a)) => &mut a[*i],
        (s, other) => panic!("{path}: {s:?} into {other}"),
    });
    *slot = value;
}

/// One case's document: `doc` with the leaf at `path` set to `value`, written out.
#[derive(Clone, Debug)]
pub struct Edit {
    pub path: LeafPath,
    pub value: Number,
    pub text: String,
}

/// For every leaf of `leaves`, `doc` with the leaf set in turn to each of `values_for` its
/// own value, written out as TOML text.
///
/// Panics (naming `context`, the file) if a written document does not read back holding
/// the value bit for bit: the case would test some other value than the one it names.
pub fn edits(
    context: &str,
    doc: &toml::Value,
    leaves: &[Leaf],
    values_for: impl Fn(Number) -> Vec<Number>,
) -> Vec<Edit> {
    let mut out = Vec::new();
    for leaf in leaves {
        for value in values_for(leaf.value) {
            let mut edited = doc.clone();
            set_leaf(&mut edited, &leaf.path, value.to_toml());
            let text = toml::to_string(&edited)
                .unwrap_or_else(|e| panic!("{context}: {} = {value}: {e}", leaf.path));
            let back: toml::Value = toml::from_str(&text)
                .unwrap_or_else(|e| panic!("{context}: {} = {value}: {e}\n{text}", leaf.path));
            let got = leaf_at(&back, &leaf.path);
            assert!(
                got.is_some_and(|v| value.is_held_by(v)),
                "{context}: {} = {value} did not survive writing out (read {got:?}):\n{text}",
                leaf.path
            );
            out.push(Edit {
                path: leaf.path.clone(),
                value,
                text,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(text: &str) -> toml::Value {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn leaves_are_found_in_tables_and_arrays_and_named_three_ways() {
        let d = doc("kind = \"pid\"\n[fuzzy]\nsets = 3\ncorrection_gains = [1.0, 2.5]\n");
        let leaves = numeric_leaves(&d);
        let names: Vec<String> = leaves.iter().map(|l| l.path.to_string()).collect();
        assert_eq!(
            names,
            [
                "fuzzy.correction_gains[0]",
                "fuzzy.correction_gains[1]",
                "fuzzy.sets"
            ]
        );
        let gain = &leaves[1].path;
        assert_eq!(gain.table_keys(), "fuzzy.correction_gains");
        assert_eq!(gain.last_key(), "correction_gains");
        assert_eq!(gain.first_key(), Some("fuzzy"));
        assert_eq!(leaves[2].value, Number::Int(3));
        assert_eq!(leaf_at(&d, gain), Some(&toml::Value::Float(2.5)));
    }

    #[test]
    fn a_leaf_the_document_leaves_out_is_set_with_its_tables() {
        let mut d = doc("[plan]\nduration = 41.05\n");
        let mass = LeafPath::of_keys(&["robot", "box_mass"]);
        assert_eq!(leaf_at(&d, &mass), None);
        set_leaf(&mut d, &mass, toml::Value::Float(-1.0));
        assert_eq!(leaf_at(&d, &mass), Some(&toml::Value::Float(-1.0)));
    }

    #[test]
    fn every_edit_holds_its_value_and_only_it() {
        let d = doc("[swing]\ndamping = 0.5\nsubsteps = 4\n");
        let leaves = numeric_leaves(&d);
        let e = edits("test", &d, &leaves, |_| {
            vec![Number::Float(f64::NAN), Number::Int(i64::MIN)]
        });
        assert_eq!(e.len(), 4);
        for edit in &e {
            let back: toml::Value = toml::from_str(&edit.text).unwrap();
            assert!(edit.value.is_held_by(leaf_at(&back, &edit.path).unwrap()));
        }
        assert!(e[0].text.contains("substeps = 4") && e[0].text.contains("nan"));
    }
}
