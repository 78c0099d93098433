//! Range checks of configuration values, collected with their dotted keys.

use std::fmt;

/// An allowed range of a numeric value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// lo < v ≤ hi
    OpenClosed(f64, f64),
    /// lo ≤ v ≤ hi
    Closed(f64, f64),
    /// lo < v < hi
    Open(f64, f64),
    /// v > lo
    Above(f64),
    /// v ≥ lo
    AtLeast(f64),
    /// v > lo, or +∞ (a limit that may be switched off)
    AboveOrInfinite(f64),
}

impl Range {
    /// Does `v` lie in the range? NaN never does.
    pub fn contains(&self, v: f64) -> bool {
        match *self {
            Range::OpenClosed(lo, hi) => v > lo && v <= hi,
            Range::Closed(lo, hi) => v >= lo && v <= hi,
            Range::Open(lo, hi) => v > lo && v < hi,
            Range::Above(lo) => v > lo && v.is_finite(),
            Range::AtLeast(lo) => v >= lo && v.is_finite(),
            Range::AboveOrInfinite(lo) => v > lo,
        }
    }
    /// The same lower bound, also allowing +∞.
    pub fn or_infinite(self) -> Range {
        match self {
            Range::Above(lo) => Range::AboveOrInfinite(lo),
            other => other,
        }
    }
    /// v > 0 (and finite).
    pub const POSITIVE: Range = Range::Above(0.0);
    /// v ≥ 0 (and finite).
    pub const NON_NEGATIVE: Range = Range::AtLeast(0.0);
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Range::OpenClosed(lo, hi) => write!(f, "({lo}, {hi}]"),
            Range::Closed(lo, hi) => write!(f, "[{lo}, {hi}]"),
            Range::Open(lo, hi) => write!(f, "({lo}, {hi})"),
            Range::Above(lo) => write!(f, "> {lo}"),
            Range::AtLeast(lo) => write!(f, ">= {lo}"),
            Range::AboveOrInfinite(lo) => write!(f, "> {lo}, or inf for no limit"),
        }
    }
}

/// One refused value.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Full dotted key, e.g. `gait.waveform.hip.k_s`.
    pub key: String,
    /// The value as given.
    pub value: String,
    /// What is allowed, in words or as a range.
    pub allowed: String,
    /// Other keys that decide the check jointly with `key` (full key, value), e.g. the duration
    /// and the time step of a step limit: the error blames whichever of them was set last.
    pub related: Vec<(String, String)>,
}

/// Collects violations while walking the configuration tree.
#[derive(Debug, Default)]
pub struct Checker {
    prefix: Vec<String>,
    /// Everything refused so far.
    pub violations: Vec<Violation>,
}

impl Checker {
    /// Check the fields of a sub-table named `name`.
    pub fn scope(&mut self, name: &str, f: impl FnOnce(&mut Checker)) {
        self.prefix.push(name.to_string());
        f(self);
        self.prefix.pop();
    }

    fn key(&self, field: &str) -> String {
        let mut k = self.prefix.join(".");
        if !k.is_empty() {
            k.push('.');
        }
        k.push_str(field);
        k
    }

    /// Refuse `value` unless it lies in `range`.
    pub fn range(&mut self, field: &str, value: f64, range: Range) {
        if !range.contains(value) {
            self.violations.push(Violation {
                key: self.key(field),
                value: format!("{value}"),
                allowed: range.to_string(),
                related: Vec::new(),
            });
        }
    }

    /// Refuse an integer `value` outside `lo..=hi`.
    pub fn int(&mut self, field: &str, value: i64, lo: i64, hi: Option<i64>) {
        let ok = value >= lo && hi.is_none_or(|h| value <= h);
        if !ok {
            let allowed = match hi {
                Some(h) => format!("an integer in [{lo}, {h}]"),
                None => format!("an integer >= {lo}"),
            };
            self.violations.push(Violation {
                key: self.key(field),
                value: value.to_string(),
                allowed,
                related: Vec::new(),
            });
        }
    }

    /// Refuse unless `ok`; `allowed` says in words what is allowed.
    pub fn require(&mut self, field: &str, ok: bool, value: impl fmt::Display, allowed: &str) {
        if !ok {
            self.violations.push(Violation {
                key: self.key(field),
                value: value.to_string(),
                allowed: allowed.to_string(),
                related: Vec::new(),
            });
        }
    }

    /// Refuse unless `ok`, for a check that several fields decide together (`fields`: (field,
    /// value), relative to the current scope, or absolute with a leading `/`). The error names
    /// whichever field a layer set last (see [`super::Layers::build`]).
    pub fn joint(&mut self, fields: &[(&str, f64)], ok: bool, allowed: &str) {
        if ok || fields.is_empty() {
            return;
        }
        let key = |f: &str| match f.strip_prefix('/') {
            Some(abs) => abs.to_string(),
            None => self.key(f),
        };
        self.violations.push(Violation {
            key: key(fields[0].0),
            value: fields[0].1.to_string(),
            allowed: allowed.to_string(),
            related: fields[1..]
                .iter()
                .map(|(f, v)| (key(f), v.to_string()))
                .collect(),
        });
    }
}

/// A configuration section that knows the allowed ranges of its values.
pub trait Validate {
    /// Record every out-of-range value in `c`.
    fn validate(&self, c: &mut Checker);

    /// All violations of this section, with keys relative to it.
    fn violations(&self) -> Vec<Violation> {
        let mut c = Checker::default();
        self.validate(&mut c);
        c.violations
    }
}

/// A section whose allowed ranges depend on values elsewhere in the tree `T` it sits in (a start
/// height below the gantry's, a step bounded by the scenario's duration). The tree's own
/// [`Validate`] calls it with itself.
pub trait ValidateIn<T> {
    /// Record every out-of-range value in `c`; bounds that depend on other sections are read
    /// from `tree`.
    fn validate_in(&self, tree: &T, c: &mut Checker);
}
