//! The `[population]` of a study: its settings checked, every key a patient sets read by the
//! system and not a study parameter, and each drawn patient's configuration accepted before the
//! first evaluation ([`patients`]).

use super::super::population::{Patient, PopulationSpec, MAX_PATIENTS};
use super::super::space::Space;
use super::super::system::{reads_key, System};
use super::error::{find_case_line, find_line, At, StudyError};
use super::series::SeriesBounds;
use crate::config::{Layers, Origin};
use crate::Config;

/// The patients of `pop` drawn at `seed` over the base configuration, each checked as the base
/// one is (files it names included); their series lengths go into `windows`.
#[allow(clippy::too_many_arguments)]
pub(super) fn patients(
    at: At,
    pop: &PopulationSpec,
    system: &dyn System,
    space: &Space,
    base: &Layers<Config>,
    base_built: &Config,
    seed: u64,
    windows: &mut SeriesBounds,
) -> Result<Vec<Patient>, StudyError> {
    if let Some((k, m)) = pop.check().into_iter().next() {
        // `vary[i]`: the line of the i-th [[population.vary]]'s range or scale.
        let vary = k
            .strip_prefix("vary[")
            .and_then(|r| r.strip_suffix(']'))
            .and_then(|i| i.parse::<usize>().ok());
        let line = match vary {
            Some(i) => find_line(at.text, "population.vary", i, "range")
                .or_else(|| find_line(at.text, "population.vary", i, "scale"))
                .or_else(|| find_case_line(at.text, "population.vary", i)),
            None => find_line(at.text, "population", 0, &k),
        };
        return Err(at.line(line, format!("population.{k}"), m));
    }
    keys(at, pop, system, space)?;
    if pop.trajectory && !reads_key(system.keys(), "gait.desired.fourier.hip.a0") {
        let msg = format!(
            "the {} system has no desired gait trajectory to perturb",
            system.name()
        );
        return Err(at.err("population", 0, "trajectory", "population.trajectory", msg));
    }
    let n = (pop.size.max(1) as u64).saturating_mul(pop.case.len().max(1) as u64);
    if n > MAX_PATIENTS {
        let msg = format!(
            "{} patients x {} cases = {n} runs per evaluation; the limit is {MAX_PATIENTS}",
            pop.size,
            pop.case.len(),
        );
        return Err(at.err("population", 0, "size", "population.size", msg));
    }
    let patients = pop
        .sample(base_built, seed)
        .map_err(|m| at.err("population", 0, "", "population", m))?;
    // Each patient's configuration is refused as the base one would be, files it names (a CSV
    // motion, a desired-trajectory CSV) included, before the first evaluation.
    let cases = pop.case.len().max(1);
    for (i, p) in patients.iter().enumerate() {
        let (who, table, k) = if pop.case.is_empty() {
            (format!("patient {i}"), "population", 0)
        } else {
            let c = i % cases;
            (
                format!("patient {} in population.case[{c}]", i / cases),
                "population.case",
                c,
            )
        };
        let refuse = |e: String| {
            let key = if pop.case.is_empty() {
                "population".to_string()
            } else {
                format!("population.case[{k}]")
            };
            let msg = format!("{who} is refused by the configuration: {e}");
            at.line(find_case_line(at.text, table, k), key, msg)
        };
        let mut l = base.clone();
        for (key, v) in p {
            l.set_value(key, v.clone(), Origin::Preset(who.clone()))
                .map_err(|e| refuse(e.to_string()))?;
        }
        l.build()
            .map_err(|e| e.to_string())
            .and_then(|c| system.preflight(&c).map(|()| c))
            .map(|c| windows.see(system, &c))
            .map_err(refuse)?;
    }
    Ok(patients)
}

/// Every key a patient sets must be read by the system and must not be a study parameter (the
/// parameter's value would replace the patient's: nothing varies).
fn keys(
    at: At,
    pop: &PopulationSpec,
    system: &dyn System,
    space: &Space,
) -> Result<(), StudyError> {
    let keys = pop
        .vary
        .iter()
        .enumerate()
        .map(|(k, v)| ("population.vary", k, "key", v.key.clone()))
        .chain(
            pop.case_keys()
                .into_iter()
                .map(|(k, key)| ("population.case", k, "", key)),
        );
    for (table, k, field, key) in keys {
        let full = if field.is_empty() {
            format!("{table}[{k}].{key}")
        } else {
            format!("{table}[{k}].{field}")
        };
        let line_key = if field.is_empty() {
            key.as_str()
        } else {
            field
        };
        if !reads_key(system.keys(), &key) {
            let msg = format!(
                "`{key}` is not read by the {} system (its keys: {})",
                system.name(),
                system.keys().join(", ")
            );
            return Err(at.err(table, k, line_key, full, msg));
        }
        if space.params.iter().any(|p| p.key == key) {
            let msg = format!(
                "`{key}` is a study parameter: its value in each evaluation replaces the \
                 patient's, so this varies nothing"
            );
            return Err(at.err(table, k, line_key, full, msg));
        }
    }
    Ok(())
}
