//! Ensembles of randomly re-packed specimens (microstructural scatter).
//!
//! Member k of an ensemble packs its specimen with seed `member_seed(base, k)` and runs the
//! scene's test; a cyclic ensemble over several stress ratios runs every member at every ratio.
//! Members are independent rayon tasks. Each finished member is handed to a [`MemberStore`] as
//! it finishes (the output layer keeps one file per member), so a killed ensemble resumes with
//! only the missing members recomputed, and the tables are assembled in plan order: the
//! results do not depend on the thread count or on the order members finished in.

pub mod psn;
pub mod stats;
pub mod summary;

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::lab::{run_cyclic_scene, run_monotonic_scene};
use crate::scene::{Scene, TestSection};

/// Packing seed of member `k`: a SplitMix64 mix of the base seed and k, so neighbouring members
/// get unrelated packings and member k's seed does not depend on the ensemble size.
pub fn member_seed(base: u64, k: usize) -> u64 {
    let mut z = base
        .wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k as u64 + 1))
        .wrapping_add(0x2545_F491_4F6C_DD1D);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One ensemble member's outputs.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Member {
    /// Member index.
    pub index: usize,
    /// Packing seed.
    pub seed: u64,
    /// Stress ratio (cyclic members only).
    pub stress_ratio: Option<f64>,
    /// Scalar outputs by name (unit-suffixed names as in `summary.json`).
    pub values: BTreeMap<String, f64>,
    /// Modulus ratio against cycle (cyclic members only), for the overlay plot.
    pub degradation: Vec<(f64, f64)>,
    /// Wall time of the member (s); not part of the tables, which must not depend on timing.
    pub wall_s: f64,
    /// Failure message if the member's run failed (then `values` is empty).
    pub error: Option<String>,
    /// Fingerprint of the scene text the member was run with.
    pub scene_key: u64,
}

/// `Ok` if at least one member produced a result; otherwise the error a command reports (it
/// has no statistics to give), naming the first member's failure and where the member
/// files are.
pub fn require_results(
    members: &[Member],
    member_files: &std::path::Path,
) -> crate::error::Result<()> {
    match members.iter().find_map(|m| m.error.as_ref()) {
        Some(first) if members.iter().all(|m| m.error.is_some()) => {
            Err(crate::error::Error::Failed(format!(
                "every one of the {} member runs failed, so there are no statistics (the \
                 member files in {} say why each failed); the first: {first}",
                members.len(),
                member_files.display()
            )))
        }
        _ if members.is_empty() => Err(crate::error::Error::Failed(
            "the ensemble has no member runs".into(),
        )),
        _ => Ok(()),
    }
}

/// What an ensemble runs.
#[derive(Debug, Clone)]
pub struct EnsembleSpec {
    /// The scene (its seed is the base seed).
    pub scene: Scene,
    /// Number of members.
    pub samples: usize,
    /// Stress ratios of a cyclic ensemble (empty: the scene's own).
    pub stress_ratios: Vec<f64>,
}

/// Where finished members are kept, so that an interrupted ensemble can resume.
pub trait MemberStore: Sync {
    /// The stored member run (index, stress ratio), if there is one.
    fn load(&self, index: usize, stress_ratio: Option<f64>) -> Option<Member>;
    /// Keeps a finished member (whole or not at all).
    fn save(&self, m: &Member) -> Result<()>;
}

/// The member runs of an ensemble: (index, stress ratio) in a fixed order.
pub fn plan(spec: &EnsembleSpec) -> Vec<(usize, Option<f64>)> {
    let cyclic = matches!(spec.scene.file.test, TestSection::Cyclic(_));
    let mut v = Vec::new();
    for k in 0..spec.samples {
        if cyclic && !spec.stress_ratios.is_empty() {
            v.extend(spec.stress_ratios.iter().map(|&sr| (k, Some(sr))));
        } else if let TestSection::Cyclic(t) = &spec.scene.file.test {
            v.push((k, Some(t.stress_ratio)));
        } else {
            v.push((k, None));
        }
    }
    v
}

/// FNV-1a fingerprint of the scene text and the model revision (stable across runs and
/// platforms).
pub fn scene_key(text: &str) -> u64 {
    // The model revision is part of the key: members of an older model are not reused.
    crate::fingerprint::Fingerprint::new()
        .text(text)
        .bytes(crate::solver::MODEL_REVISION.to_le_bytes())
        .value()
}

/// Runs the missing members of an ensemble (all of them unless `resume`), in parallel, saving
/// each in `store` as it finishes; `done` is called after each member. Returns every member
/// in plan order. A stored member of another scene (`key`) is run again.
pub fn run_members(
    spec: &EnsembleSpec,
    key: u64,
    resume: bool,
    store: &dyn MemberStore,
    done: &(dyn Fn(&Member) + Sync),
) -> Result<Vec<Member>> {
    let runs = plan(spec);
    let base = spec.scene.file.specimen.seed;
    let members: Vec<Result<Member>> = runs
        .par_iter()
        .map(|&(k, sr)| {
            if resume && let Some(m) = store.load(k, sr).filter(|m| m.scene_key == key) {
                done(&m);
                return Ok(m);
            }
            let m = run_member(&spec.scene, key, k, member_seed(base, k), sr);
            store.save(&m)?;
            done(&m);
            Ok(m)
        })
        .collect();
    members.into_iter().collect()
}

/// Runs plan entry `task` alone and stores it: one task of a job array.
pub fn run_task(
    spec: &EnsembleSpec,
    key: u64,
    task: usize,
    store: &dyn MemberStore,
) -> Result<Member> {
    let runs = plan(spec);
    let &(k, sr) = runs.get(task).ok_or_else(|| {
        crate::error::Error::from(crate::error::InputError {
            file: "command line".into(),
            line: None,
            field: "--task".into(),
            value: task.to_string(),
            allowed: format!("a plan index from 0 to {}", runs.len().saturating_sub(1)),
        })
    })?;
    let m = run_member(
        &spec.scene,
        key,
        k,
        member_seed(spec.scene.file.specimen.seed, k),
        sr,
    );
    store.save(&m)?;
    Ok(m)
}

/// The stored members of this scene (`key`) in plan order, and the plan indices that have
/// none: what a job array has delivered so far.
pub fn stored_members(
    spec: &EnsembleSpec,
    key: u64,
    store: &dyn MemberStore,
) -> (Vec<Member>, Vec<usize>) {
    let mut found = Vec::new();
    let mut missing = Vec::new();
    for (i, &(k, sr)) in plan(spec).iter().enumerate() {
        match store.load(k, sr).filter(|m| m.scene_key == key) {
            Some(m) => found.push(m),
            None => missing.push(i),
        }
    }
    (found, missing)
}

/// Runs one member; a failed run is recorded, not fatal.
fn run_member(scene: &Scene, key: u64, index: usize, seed: u64, sr: Option<f64>) -> Member {
    let mut sc = scene.clone().with_seed(seed);
    if let (Some(sr), TestSection::Cyclic(t)) = (sr, &mut sc.file.test) {
        t.stress_ratio = sr;
    }
    let mut m = Member {
        index,
        seed,
        stress_ratio: sr,
        values: BTreeMap::new(),
        degradation: Vec::new(),
        wall_s: 0.0,
        error: None,
        scene_key: key,
    };
    let start = std::time::Instant::now();
    let mut put = |name: &str, v: f64| {
        m.values.insert(name.to_string(), v);
    };
    match &sc.file.test {
        TestSection::Monotonic(_) => match run_monotonic_scene(&sc, &mut |_| {}) {
            Ok(r) => {
                let s = &r.summary;
                put("flexural_strength_mpa", s.flexural_strength_mpa);
                put("flexural_modulus_mpa", s.flexural_modulus_mpa);
                put("strain_at_peak", s.strain_at_peak);
                put("peak_load_n", s.peak_load_n);
                put("deflection_at_peak_mm", s.deflection_at_peak_mm);
                put("particles", s.particles as f64);
                put("bonds", s.bonds as f64);
                put("broken_bonds", s.broken_bonds as f64);
                put("porosity", s.porosity);
                put("coordination_number", s.coordination_number);
                put("steps", s.steps as f64);
            }
            Err(e) => m.error = Some(e.to_string()),
        },
        TestSection::Cyclic(_) => match run_cyclic_scene(&sc, &mut |_| {}) {
            Ok(r) => {
                let s = &r.summary;
                put("cycles_to_failure", s.cycles_to_failure);
                put(
                    "log10_cycles_to_failure",
                    s.cycles_to_failure.max(1.0).log10(),
                );
                put("runout", if s.runout { 1.0 } else { 0.0 });
                put("initial_modulus_mpa", s.initial_modulus_mpa);
                put("ultimate_load_n", s.ultimate_load_n);
                put("peak_load_n", s.peak_load_n);
                put("explicit_cycles", s.explicit_cycles as f64);
                put("particles", s.particles as f64);
                put("bonds", s.bonds as f64);
                let e0 = r.result.initial_modulus;
                m.degradation = r
                    .result
                    .cycles
                    .iter()
                    .map(|c| (c.cycle, c.modulus / e0))
                    .collect();
            }
            Err(e) => m.error = Some(e.to_string()),
        },
    }
    m.wall_s = start.elapsed().as_secs_f64();
    m
}

/// `ensemble.csv`: one row per member run, every scalar output as a column (the union of the
/// members' names, sorted), `error` last.
pub fn members_csv(members: &[Member]) -> String {
    let mut names: Vec<&String> = members.iter().flat_map(|m| m.values.keys()).collect();
    names.sort();
    names.dedup();
    let mut s = String::from("member,seed,stress_ratio");
    for n in &names {
        s.push(',');
        s.push_str(n);
    }
    s.push_str(",error\n");
    for m in members {
        s.push_str(&format!(
            "{},{},{}",
            m.index,
            m.seed,
            m.stress_ratio.map_or(String::new(), |v| format!("{v}"))
        ));
        for n in &names {
            s.push(',');
            if let Some(v) = m.values.get(*n) {
                s.push_str(&format!("{v:e}"));
            }
        }
        s.push(',');
        if let Some(e) = &m.error {
            s.push('"');
            s.push_str(&e.replace('"', "'"));
            s.push('"');
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(index: usize, error: Option<&str>) -> Member {
        Member {
            index,
            seed: member_seed(1, index),
            stress_ratio: None,
            values: if error.is_none() {
                BTreeMap::from([("flexural_strength_mpa".to_string(), 0.07)])
            } else {
                BTreeMap::new()
            },
            degradation: Vec::new(),
            wall_s: 0.1,
            error: error.map(str::to_string),
            scene_key: 0,
        }
    }

    #[test]
    fn an_ensemble_whose_every_member_failed_has_no_result() {
        let dir = std::path::Path::new("out/members");
        let failed = [member(0, Some("energy_blow_up: a")), member(1, Some("b"))];
        let e = require_results(&failed, dir).unwrap_err();
        assert!(!e.is_input());
        assert!(
            e.to_string().contains("every one of the 2")
                && e.to_string().contains("energy_blow_up")
        );
        assert!(require_results(&[], dir).is_err());
        let one_ok = [member(0, Some("a")), member(1, None)];
        assert!(require_results(&one_ok, dir).is_ok());
    }
}
