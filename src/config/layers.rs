//! Layered configuration: defaults → preset → `--config FILE` → `--set key=value`, for any
//! configuration tree that serialises to a TOML table and knows its ranges ([`Validate`]).

use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::{Validate, Violation};

/// Where a configuration value came from, for error messages.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// The built-in defaults.
    Default,
    /// A named preset (a condition or scenario).
    Preset(String),
    /// A TOML file.
    File(PathBuf),
    /// A `--set key=value` argument.
    Set(String),
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::Default => write!(f, "defaults"),
            Origin::Preset(p) => write!(f, "preset {p}"),
            Origin::File(p) => write!(f, "{}", p.display()),
            Origin::Set(a) => write!(f, "--set {a}"),
        }
    }
}

/// A refused configuration. Every variant names the source, and where it applies the key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A `--set` argument is not of the form `dotted.key=value`.
    #[error("--set {arg}: {reason}")]
    Assignment {
        /// The argument as given.
        arg: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An unknown key or a value of the wrong type.
    #[error("{origin}: key `{key}`: {message}")]
    Invalid {
        /// Where the value came from.
        origin: Origin,
        /// Full dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Values outside their allowed ranges.
    #[error("{}", format_violations(.0))]
    OutOfRange(Vec<(Origin, Violation)>),
}

fn format_violations(v: &[(Origin, Violation)]) -> String {
    v.iter()
        .map(|(o, v)| {
            format!(
                "{o}: key `{}` = {} is out of range; allowed: {}",
                v.key, v.value, v.allowed
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A configuration of type `C` being assembled from layers.
#[derive(Debug, Clone)]
pub struct Layers<C> {
    tree: toml::Table,
    /// (dotted key, origin) for every leaf a layer set, in order.
    set_by: Vec<(String, Origin)>,
    base_origin: Origin,
    /// The tree's type, built by [`Layers::build`] (the layers hold only TOML).
    tree_type: PhantomData<fn() -> C>,
}

impl<C: Serialize + DeserializeOwned + Validate> Layers<C> {
    /// Start from a complete configuration (the defaults, possibly with a preset applied).
    pub fn new(base: &C, origin: Origin) -> Self {
        let tree = toml::Table::try_from(base).expect("configuration serialises to a table");
        Layers {
            tree,
            set_by: Vec::new(),
            base_origin: origin,
            tree_type: PhantomData,
        }
    }

    /// Merge a TOML file.
    pub fn file(&mut self, path: &Path) -> Result<&mut Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|reason| ConfigError::Io {
            path: path.to_path_buf(),
            reason,
        })?;
        self.toml_text(&text, Origin::File(path.to_path_buf()))
    }

    /// Merge TOML text from `origin` (a file's contents, or a study's `[config]` table).
    pub fn toml_text(&mut self, text: &str, origin: Origin) -> Result<&mut Self, ConfigError> {
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ConfigError::Syntax {
                    path: match &origin {
                        Origin::File(p) => p.clone(),
                        other => PathBuf::from(other.to_string()),
                    },
                    message: e.to_string().trim_end().to_string(),
                })?;
        Ok(self.table(&table, origin))
    }

    /// Merge an already parsed table.
    pub fn table(&mut self, table: &toml::Table, origin: Origin) -> &mut Self {
        let mut leaves = Vec::new();
        merge(&mut self.tree, table, String::new(), &mut leaves);
        self.set_by
            .extend(leaves.into_iter().map(|k| (k, origin.clone())));
        self
    }

    /// Apply one `dotted.key=value` assignment. The value is read as a TOML value
    /// (number, boolean, string in quotes, array); anything else is taken as a bare string.
    pub fn set(&mut self, assignment: &str) -> Result<&mut Self, ConfigError> {
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| ConfigError::Assignment {
                arg: assignment.to_string(),
                reason: "expected dotted.key=value".into(),
            })?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            return Err(ConfigError::Assignment {
                arg: assignment.to_string(),
                reason: "the key is empty or has an empty part".into(),
            });
        }
        let value = parse_value(raw.trim());
        self.set_value(key, value, Origin::Set(assignment.to_string()))
    }

    /// Set one dotted key to a value.
    pub fn set_value(
        &mut self,
        key: &str,
        value: toml::Value,
        origin: Origin,
    ) -> Result<&mut Self, ConfigError> {
        let parts: Vec<&str> = key.split('.').map(str::trim).collect();
        let mut table = &mut self.tree;
        for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
            let entry = table
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            match entry {
                toml::Value::Table(t) => table = t,
                _ => {
                    return Err(ConfigError::Invalid {
                        origin,
                        key: parts[..=i].join("."),
                        message: "is a value, not a table".into(),
                    })
                }
            }
        }
        let leaf = parts[parts.len() - 1].to_string();
        if matches!(table.get(&leaf), Some(toml::Value::Table(_))) {
            return Err(ConfigError::Invalid {
                origin,
                key: key.to_string(),
                message: "is a table; set one of its keys".into(),
            });
        }
        table.insert(leaf, value);
        self.set_by.push((parts.join("."), origin));
        Ok(self)
    }

    /// Index in `set_by` of the layer that set `key` last.
    fn last_set(&self, key: &str) -> Option<usize> {
        self.set_by.iter().rposition(|(k, _)| {
            k == key || key.starts_with(&format!("{k}.")) || k.starts_with(&format!("{key}."))
        })
    }

    /// Where the value at `key` came from.
    pub fn origin_of(&self, key: &str) -> Origin {
        self.last_set(key)
            .map(|i| self.set_by[i].1.clone())
            .unwrap_or_else(|| self.base_origin.clone())
    }

    /// A violation decided by several keys blames the one a layer set last (the others are
    /// named in its allowed range with their values).
    fn attribute(&self, mut v: Violation) -> Violation {
        if v.related.is_empty() {
            return v;
        }
        let mut all = vec![(v.key.clone(), v.value.clone())];
        all.append(&mut v.related);
        let blamed = (0..all.len())
            .max_by_key(|&i| self.last_set(&all[i].0).map(|n| n + 1).unwrap_or(0))
            .unwrap_or(0);
        let (key, value) = all.remove(blamed);
        let others: Vec<String> = all.iter().map(|(k, x)| format!("{k} = {x}")).collect();
        Violation {
            key,
            value,
            allowed: format!("{} (with {})", v.allowed, others.join(", ")),
            related: all,
        }
    }

    /// Deserialise and validate.
    pub fn build(&self) -> Result<C, ConfigError> {
        let value = toml::Value::Table(self.tree.clone());
        let config: C = serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            // The deserialiser's own message, without its "in `path`" trailer.
            let inner = e.inner().to_string();
            let message = inner.lines().next().unwrap_or("").trim().to_string();
            let key = match unknown_field(&message) {
                Some(field) if path == "." || path.is_empty() => field.to_string(),
                Some(field) if path == field || path.ends_with(&format!(".{field}")) => path,
                Some(field) => format!("{path}.{field}"),
                None => path,
            };
            ConfigError::Invalid {
                origin: self.origin_of(&key),
                key,
                message,
            }
        })?;
        let violations = config.violations();
        if violations.is_empty() {
            Ok(config)
        } else {
            Err(ConfigError::OutOfRange(
                violations
                    .into_iter()
                    .map(|v| self.attribute(v))
                    .map(|v| (self.origin_of(&v.key), v))
                    .collect(),
            ))
        }
    }
}

fn unknown_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("unknown field `")?;
    rest.split('`').next()
}

fn merge(into: &mut toml::Table, from: &toml::Table, prefix: String, leaves: &mut Vec<String>) {
    for (k, v) in from {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (into.get_mut(k), v) {
            (Some(toml::Value::Table(dst)), toml::Value::Table(src)) => {
                merge(dst, src, key, leaves)
            }
            _ => {
                into.insert(k.clone(), v.clone());
                leaves.push(key);
            }
        }
    }
}

/// Read a `--set` value: a TOML value if it parses as one, otherwise a bare string.
pub fn parse_value(raw: &str) -> toml::Value {
    format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}
