//! The patient's walking motion tabulated once on the times a run reads it, and kept for the
//! study's next runs.
//!
//! Walking's motion (`docs/model.md` §3.4: x_p = s·(v τ + A sin 2πfτ), z_p = z_p0 + s·B sin 2πfτ)
//! is the same for every evaluation of a study that shares its scenario, yet every run
//! evaluates it afresh: a sine per RK4 stage time and a sine and cosine per control tick, about
//! an eighth of a batch's time. A [`MotionTable`] holds the values at the times a run asks for —
//! the plant input (x_p, z_p) at every step end and half step, the [`PatientSample`] at every
//! step end — each stored beside the bits of its time. A lookup returns the stored value only
//! when the time's bits match, and otherwise computes it, so a run reads exactly what it would
//! compute: the table changes no result, only the time.
//!
//! [`MotionTable::shared`] keeps the last [`KEPT`] tables of the process (a study's batches, or
//! a bench's repetitions, find theirs); a table is built only for a walking scenario of at most
//! [`MAX_STEPS`] plant steps (about 12 MB for walking's 25 s at 2e-4 s).

use std::sync::{Arc, Mutex};

use super::scenario::{Motion, PatientSample, Scenario};

/// The most plant steps a table is built for (≈ 48 MB).
pub const MAX_STEPS: usize = 500_000;
/// The tables the process keeps (≈ 12 MB each for walking's 25 s).
pub const KEPT: usize = 4;
/// The scenarios asked for once, without a table, that the process remembers
/// ([`MotionTable::reused`]).
pub const SEEN: usize = 16;

/// The process's tables ([`MotionTable::shared`]).
static TABLES: TableCache = TableCache::new();

/// Up to [`KEPT`] tables, newest last, and up to [`SEEN`] (scenario, dt bits, steps) asked
/// for once without one, newest last.
struct TableCache(
    Mutex<Vec<Arc<MotionTable>>>,
    Mutex<Vec<(Scenario, u64, usize)>>,
);

impl TableCache {
    const fn new() -> Self {
        TableCache(Mutex::new(Vec::new()), Mutex::new(Vec::new()))
    }

    /// Whether `scenario`, `dt`, `n_steps` was asked for before; remembered now if not.
    fn seen_before(&self, scenario: &Scenario, dt: f64, n_steps: usize) -> bool {
        let mut seen = self.1.lock().unwrap_or_else(|e| e.into_inner());
        let key = (dt.to_bits(), n_steps);
        if let Some(i) = seen
            .iter()
            .position(|(s, d, n)| (*d, *n) == key && s == scenario)
        {
            seen.remove(i);
            return true;
        }
        if seen.len() >= SEEN {
            seen.remove(0);
        }
        seen.push((scenario.clone(), key.0, key.1));
        false
    }

    /// The kept table of `scenario`, `dt`, `n_steps`, if there is one.
    fn find(&self, scenario: &Scenario, dt: f64, n_steps: usize) -> Option<Arc<MotionTable>> {
        Self::found(
            &self.0.lock().unwrap_or_else(|e| e.into_inner()),
            scenario,
            dt,
            n_steps,
        )
    }

    fn found(
        tables: &[Arc<MotionTable>],
        scenario: &Scenario,
        dt: f64,
        n_steps: usize,
    ) -> Option<Arc<MotionTable>> {
        tables
            .iter()
            .find(|m| m.dt_bits == dt.to_bits() && m.n_steps == n_steps && m.scenario == *scenario)
            .cloned()
    }

    /// The kept table of `scenario`, `dt`, `n_steps`, or one built (and kept) if it was asked
    /// for before ([`MotionTable::reused`]).
    fn reused(&self, scenario: &Scenario, dt: f64, n_steps: usize) -> Option<Arc<MotionTable>> {
        self.find(scenario, dt, n_steps).or_else(|| {
            self.seen_before(scenario, dt, n_steps)
                .then(|| self.get(scenario, dt, n_steps))
        })
    }

    /// The table of `scenario`, `dt`, `n_steps`: a kept one, or built and kept.
    fn get(&self, scenario: &Scenario, dt: f64, n_steps: usize) -> Arc<MotionTable> {
        if let Some(m) = self.find(scenario, dt, n_steps) {
            return m;
        }
        // Built outside the lock: two threads may both build it; either copy is the same.
        let table = Arc::new(MotionTable::new(scenario, dt, n_steps));
        let mut tables = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(m) = Self::found(&tables, scenario, dt, n_steps) {
            return m;
        }
        if tables.len() >= KEPT {
            tables.remove(0);
        }
        tables.push(table.clone());
        table
    }
}

/// One scenario's motion at the times of a run on the grid j·dt, j = 0…n (module doc).
#[derive(Debug)]
pub struct MotionTable {
    scenario: Scenario,
    dt_bits: u64,
    n_steps: usize,
    /// 2/dt: the position index of a time.
    inv_half: f64,
    /// (t, x_p, z_p) at t = j·dt (index 2j) and at the half step after it (index 2j + 1).
    positions: Vec<[f64; 3]>,
    /// The sample at t = j·dt (index j; its time is that of position 2j).
    samples: Vec<PatientSample>,
}

impl MotionTable {
    /// The table of `scenario` for `n_steps` plant steps of `dt` from t = 0, kept by the process;
    /// `None` for a motion that is not walking or a run longer than [`MAX_STEPS`].
    pub fn shared(scenario: &Scenario, dt: f64, n_steps: usize) -> Option<Arc<MotionTable>> {
        let tabulated = matches!(scenario.motion, Motion::Walk(_)) && n_steps <= MAX_STEPS;
        tabulated.then(|| TABLES.get(scenario, dt, n_steps))
    }

    /// The process's table of `scenario` for `n_steps` of `dt` if it keeps one, or built (and
    /// kept) the second time a run asks for it: a lane among lanes of other scenarios (a
    /// study's walking case beside its squat, one point at a time) builds its table once it
    /// recurs, while a batch of many scenarios each run once (a population's patients) builds
    /// none and pushes no kept table out.
    pub fn reused(scenario: &Scenario, dt: f64, n_steps: usize) -> Option<Arc<MotionTable>> {
        let tabulated = matches!(scenario.motion, Motion::Walk(_)) && n_steps <= MAX_STEPS;
        if !tabulated {
            return None;
        }
        TABLES.reused(scenario, dt, n_steps)
    }

    /// Tabulate `scenario` at the times [`crate::core::stream_lanes`] reads from t0 = 0: the step
    /// ends t_j = j·dt and the half steps t_j + (t_{j+1} − t_j)/2.
    fn new(scenario: &Scenario, dt: f64, n_steps: usize) -> Self {
        let mut positions = Vec::with_capacity(2 * n_steps + 2);
        let mut samples = Vec::with_capacity(n_steps + 1);
        for j in 0..=n_steps {
            let t = j as f64 * dt;
            let (x, z) = scenario.position(t);
            positions.push([t, x, z]);
            let half = t + 0.5 * ((j + 1) as f64 * dt - t);
            let (x, z) = scenario.position(half);
            positions.push([half, x, z]);
            samples.push(scenario.sample(t));
        }
        MotionTable {
            scenario: scenario.clone(),
            dt_bits: dt.to_bits(),
            n_steps,
            inv_half: 2.0 / dt,
            positions,
            samples,
        }
    }

    /// The position index of `t` when `t` is one of the table's times (its bits equal).
    #[inline(always)]
    fn index(&self, t: f64) -> Option<usize> {
        // t ≥ 0: the nearest index by truncation of t·2/dt + 1/2.
        let k = (t * self.inv_half + 0.5) as usize;
        let p = self.positions.get(k)?;
        (p[0].to_bits() == t.to_bits()).then_some(k)
    }

    /// [`Scenario::position`]`(t)`: the stored value when `t` is one of the table's times, else
    /// computed.
    #[inline(always)]
    pub fn position(&self, t: f64) -> (f64, f64) {
        match self.index(t) {
            Some(k) => (self.positions[k][1], self.positions[k][2]),
            None => self.scenario.position(t),
        }
    }

    /// [`Scenario::sample`]`(t)`: the stored value when `t` is one of the table's step ends,
    /// else computed.
    #[inline(always)]
    pub fn sample(&self, t: f64) -> PatientSample {
        match self.index(t).filter(|k| k % 2 == 0) {
            Some(k) => self.samples[k / 2],
            None => self.scenario.sample(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bws::config::{BwsConfig, ScenarioKind};

    fn walking() -> (BwsConfig, Scenario) {
        let mut c = BwsConfig::default();
        c.scenario.kind = ScenarioKind::Walk;
        let sc = Scenario::new(&c).unwrap();
        (c, sc)
    }

    #[test]
    fn a_lookup_is_the_computed_motion_bit_for_bit() {
        let (c, sc) = walking();
        let dt = c.control.plant_step;
        let n = 20_000;
        let m = MotionTable::new(&sc, dt, n);
        let bits = |(a, b): (f64, f64)| (a.to_bits(), b.to_bits());
        let sbits = |s: PatientSample| [s.x, s.xd, s.xdd, s.z, s.zd].map(f64::to_bits);
        let mut hits = 0;
        for j in 0..n {
            let t = j as f64 * dt;
            let t1 = (j + 1) as f64 * dt;
            // On the grid, half-way, and times off it (computed, not looked up).
            for t in [t, t + 0.5 * (t1 - t), t + 0.3 * dt, t1 - 1e-9] {
                assert_eq!(bits(m.position(t)), bits(sc.position(t)), "t = {t}");
                assert_eq!(sbits(m.sample(t)), sbits(sc.sample(t)), "t = {t}");
            }
            hits += usize::from(m.positions[2 * j][0] == t);
        }
        assert_eq!(hits, n);
        // Beyond the table: computed.
        let t = 2.0 * n as f64 * dt;
        assert_eq!(bits(m.position(t)), bits(sc.position(t)));
    }

    #[test]
    fn only_walking_is_tabulated_and_the_newest_tables_are_kept() {
        let (c, sc) = walking();
        let dt = c.control.plant_step;
        let cache = TableCache::new();
        let a = cache.get(&sc, dt, 1000);
        assert!(
            Arc::ptr_eq(&a, &cache.get(&sc, dt, 1000)),
            "the second run finds the table"
        );
        let b = cache.get(&sc, dt, 1001);
        let c2 = cache.get(&sc, 2.0 * dt, 1000);
        assert!(!Arc::ptr_eq(&a, &b) && !Arc::ptr_eq(&b, &c2));
        assert!(Arc::ptr_eq(&b, &cache.get(&sc, dt, 1001)), "b is kept");
        // KEPT tables in all: one more lets the oldest, a, go.
        for k in 0..KEPT - 3 {
            cache.get(&sc, dt, 2000 + k);
        }
        assert!(
            Arc::ptr_eq(&a, &cache.find(&sc, dt, 1000).unwrap()),
            "a is still kept"
        );
        cache.get(&sc, dt, 3000);
        assert!(
            cache.find(&sc, dt, 1000).is_none(),
            "a, the oldest, was let go"
        );
        // A lane among other scenarios: no table the first time, built the second.
        assert!(cache.reused(&sc, dt, 4000).is_none());
        let r = cache.reused(&sc, dt, 4000).expect("built when asked again");
        assert!(
            Arc::ptr_eq(&r, &cache.reused(&sc, dt, 4000).unwrap()),
            "and kept"
        );
        // A lookup that never builds: nothing before the table is built, the table after.
        assert!(cache.find(&sc, dt, 1002).is_none());
        let d = cache.get(&sc, dt, 1002);
        assert!(Arc::ptr_eq(&d, &cache.find(&sc, dt, 1002).unwrap()));
        assert!(MotionTable::shared(&sc, dt, 1000).is_some());
        assert!(MotionTable::shared(&sc, dt, MAX_STEPS + 1).is_none());
        let mut squat = c.clone();
        squat.scenario.kind = ScenarioKind::Squat;
        let sq = Scenario::new(&squat).unwrap();
        assert!(MotionTable::shared(&sq, dt, 1000).is_none());
        assert!(MotionTable::reused(&sq, dt, 1000).is_none());
        assert!(
            MotionTable::reused(&sq, dt, 1000).is_none(),
            "never for a squat"
        );
    }
}
