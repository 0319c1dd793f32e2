//! Campaign files (`calibrations/<name>.toml`): the scenes, the free parameters with their
//! bounds and scale, the lab data with weights, the fidelity preset, the DEM-run budget and
//! the seed. Paths are relative to the campaign file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::params::Parameter;
use crate::error::InputError;
use crate::scene::lab_data::{
    DegradationCurve, FlexuralCurve, SnPoint, read_degradation, read_flexural_curve, read_sn,
};
use crate::scene::preset::Preset;
use crate::scene::{Scene, TestSection};

/// Stage 1: contact parameters from monotonic flexural curves.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonotonicStage {
    /// Monotonic scene whose material is the starting point.
    pub scene: PathBuf,
    /// Flexural curve files, one per beam (`flexural_strain,flexural_stress_mpa`).
    pub curves: Vec<PathBuf>,
    /// Free parameters.
    pub parameters: Vec<Parameter>,
    /// Packings per parameter point (the same calibration seeds at every point).
    #[serde(default = "three")]
    pub specimens: usize,
    /// Packings per point of the initial design: the first `design_specimens` of the
    /// `specimens` calibration packings (default: all of them). Fewer make the design cheap;
    /// the surrogate then learns how the mean over all packings differs from the mean over
    /// these from the later points, which run on all of them (see `emulator.rs`).
    #[serde(default)]
    pub design_specimens: Option<usize>,
    /// Points of the initial maximin Latin hypercube (default 10 per free parameter).
    pub initial_points: Option<usize>,
    /// Points added by expected improvement after the initial design.
    #[serde(default = "default_infill")]
    pub infill_points: usize,
    /// Every how many infill points one is the surrogate's minimum instead of the expected
    /// improvement maximum (0: never, the default; 2: every other point).
    #[serde(default)]
    pub exploit_every: usize,
    /// Fresh packings (seeds never used before) that confirm the final parameters.
    #[serde(default = "three")]
    pub confirm_specimens: usize,
    /// `fit` (the default): when E0, σt0 and C0 are all free, every DEM run is made at the
    /// scene's E0 and the stress scale is fitted to each run in closed form, so the search
    /// has one dimension fewer (`src/calibrate/scale.rs`); `off`: every parameter is
    /// searched with the DEM.
    #[serde(default)]
    pub stress_scale: super::scale::StressScaleMode,
}

impl MonotonicStage {
    /// Packings per design point.
    pub fn design_packings(&self) -> usize {
        self.design_specimens.unwrap_or(self.specimens)
    }
}

/// A modulus-degradation data file and the stress ratio it was tested at.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DegradationFile {
    /// `cycle,flexural_modulus_mpa` or `cycle,modulus_ratio`.
    pub file: PathBuf,
    /// Peak stress / flexural strength of that test.
    pub stress_ratio: f64,
}

/// Stage 2: Paris-law parameters from degradation curves and S–N points, stage-1
/// parameters fixed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueStage {
    /// Cyclic scene (its material is replaced by the stage-1 result).
    pub scene: PathBuf,
    /// S–N file (`stress_ratio,cycles_to_failure,runout`).
    pub sn: Option<PathBuf>,
    /// Degradation curves.
    #[serde(default)]
    pub degradation: Vec<DegradationFile>,
    /// Weight of the S–N misfit (per decade of life, RMS).
    #[serde(default = "one")]
    pub sn_weight: f64,
    /// Weight of the degradation misfit (per unit of modulus ratio, RMS).
    #[serde(default = "five")]
    pub degradation_weight: f64,
    /// Free parameters.
    pub parameters: Vec<Parameter>,
    /// Fidelity preset of this stage's runs (default: the campaign's).
    pub fidelity: Option<Preset>,
    /// Packings per stress ratio at each parameter point.
    #[serde(default = "one_usize")]
    pub specimens: usize,
    /// Points of the initial design (default 10 per free parameter).
    pub initial_points: Option<usize>,
    /// Points added by expected improvement.
    #[serde(default = "default_infill")]
    pub infill_points: usize,
    /// Every how many infill points one is the surrogate's minimum (0: never, the default).
    #[serde(default)]
    pub exploit_every: usize,
    /// Fresh packings per stress ratio that confirm the result.
    #[serde(default = "one_usize")]
    pub confirm_specimens: usize,
    /// Stops each cyclic run at this multiple of the longest lab life at its stress ratio
    /// (see `misfit::life_caps`); a run stopped there is a runout at the cap. Bounds the cost
    /// of parameter points whose lives are far longer than the data's. Default: none, every
    /// run goes to the scene's `max_cycles`.
    #[serde(default)]
    pub life_cap: Option<f64>,
    /// S–N tests that failed at or before this cycle broke under the first loads, not by
    /// fatigue (their life has no initial modulus to fall from): they are left out of the fit
    /// and listed in `summary.json` (`sn_static_failures`). Default 1: a failure in the first
    /// load cycle.
    #[serde(default = "one")]
    pub static_failure_cycles: f64,
}

/// A campaign file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// Name used in reports.
    pub name: String,
    /// Seed of the calibration packings and the samplers (not the seed of any data).
    pub seed: u64,
    /// Fidelity preset for every DEM run (default: the scenes' own settings).
    pub fidelity: Option<Preset>,
    /// Stage 1.
    pub monotonic: MonotonicStage,
    /// Stage 2 (optional).
    pub fatigue: Option<FatigueStage>,
}

fn three() -> usize {
    3
}
fn one_usize() -> usize {
    1
}
fn one() -> f64 {
    1.0
}
fn five() -> f64 {
    5.0
}
fn default_infill() -> usize {
    10
}

/// Loaded data of stage 2.
#[derive(Debug, Clone)]
pub struct FatigueData {
    /// The stage settings.
    pub stage: FatigueStage,
    /// The cyclic scene.
    pub scene: Scene,
    /// S–N points (fatigue failures and runouts).
    pub sn: Vec<SnPoint>,
    /// S–N tests left out as static failures (`static_failure_cycles`).
    pub static_failures: Vec<SnPoint>,
    /// Degradation curves with their stress ratios.
    pub degradation: Vec<(f64, DegradationCurve)>,
}

/// A validated campaign with its scenes and data loaded.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The file as written.
    pub file: CampaignFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// Stage-1 scene.
    pub monotonic_scene: Scene,
    /// Stage-1 curves.
    pub curves: Vec<FlexuralCurve>,
    /// Stage 2, if asked for.
    pub fatigue: Option<FatigueData>,
    /// The stage-1 bounds derived from the data, once `bounds::resolve` has filled
    /// in those the file leaves out.
    pub derived_bounds: Option<super::params::DerivedBounds>,
}

fn bad(file: &str, text: &str, key: &str, value: String, allowed: String) -> InputError {
    // A parameter's field (`monotonic.parameters.<name>[.<field>]`): the line of the last
    // parameter of that name (a name given twice is wrong at its second place), or of the
    // field below it.
    if let Some((_, rest)) = key.split_once(".parameters.") {
        let (name, field) = rest.split_once('.').unwrap_or((rest, ""));
        let lines: Vec<&str> = text.lines().collect();
        let at = lines.iter().rposition(|l| {
            l.trim_start()
                .strip_prefix("name")
                .and_then(|r| r.trim_start().strip_prefix('='))
                .is_some_and(|r| r.trim().trim_matches('"') == name)
        });
        let line = at.map(|a| {
            if field.is_empty() {
                return a + 1;
            }
            lines[a..]
                .iter()
                .take_while(|l| !l.trim_start().starts_with('['))
                .position(|l| l.trim_start().starts_with(field))
                .map_or(a + 1, |k| a + k + 1)
        });
        return InputError {
            file: file.into(),
            line,
            field: key.into(),
            value,
            allowed,
        };
    }
    // The line: the first that starts with the key's last part, after the key's section
    // header if it has one (`fatigue.specimens` is looked for below `[fatigue]`).
    let last = key.rsplit('.').next().unwrap_or(key);
    let start = key
        .split_once('.')
        .and_then(|(section, _)| {
            let header = format!("[{section}]");
            text.lines().position(|l| l.trim() == header)
        })
        .unwrap_or(0);
    InputError {
        file: file.into(),
        line: text
            .lines()
            .enumerate()
            .skip(start)
            .find(|(_, l)| l.trim_start().starts_with(last))
            .map(|(k, _)| k + 1),
        field: key.into(),
        value,
        allowed,
    }
}

impl Campaign {
    /// Reads and validates a campaign file and everything it names.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| InputError {
            file: name.clone(),
            line: None,
            field: "campaign".into(),
            value: format!("unreadable ({e})"),
            allowed: "a readable TOML campaign file".into(),
        })?;
        let file: CampaignFile = toml::from_str(&text)
            .map_err(|e| crate::scene::toml_error(&e, &text, &name, "campaign"))?;
        let base = path.parent().unwrap_or(Path::new("."));
        let m = &file.monotonic;
        check_stage(&name, &text, "monotonic", &m.parameters, false)?;
        check_design(
            &name,
            &text,
            "monotonic",
            m.initial_points,
            m.infill_points,
            m.exploit_every,
            m.confirm_specimens,
        )?;
        if m.curves.len() > MAX_CURVES {
            return Err(bad(
                &name,
                &text,
                "monotonic.curves",
                format!("{} files", m.curves.len()),
                format!("1 to {MAX_CURVES} curve files"),
            ));
        }
        if m.specimens == 0 || m.specimens > MAX_SPECIMENS {
            return Err(bad(
                &name,
                &text,
                "monotonic.specimens",
                m.specimens.to_string(),
                "1–64".into(),
            ));
        }
        if let Some(d) = m.design_specimens
            && (d == 0 || d > m.specimens)
        {
            return Err(bad(
                &name,
                &text,
                "monotonic.design_specimens",
                d.to_string(),
                format!("1–{} (at most monotonic.specimens)", m.specimens),
            ));
        }
        if m.curves.is_empty() {
            return Err(bad(
                &name,
                &text,
                "monotonic.curves",
                "[]".into(),
                "at least one curve file".into(),
            ));
        }
        let mut monotonic_scene = Scene::load(&base.join(&m.scene))?;
        if !matches!(monotonic_scene.file.test, TestSection::Monotonic(_)) {
            return Err(bad(
                &name,
                &text,
                "monotonic.scene",
                m.scene.display().to_string(),
                "a scene with test.kind = \"monotonic\"".into(),
            ));
        }
        check_bounds_in_scene(&name, &text, "monotonic", &m.parameters, &monotonic_scene)?;
        if let Some(p) = file.fidelity {
            monotonic_scene = monotonic_scene.with_preset(p);
        }
        let curves = m
            .curves
            .iter()
            .map(|c| read_flexural_curve(&base.join(c)))
            .collect::<Result<Vec<_>, _>>()?;
        let fatigue = match &file.fatigue {
            None => None,
            Some(f) => Some(fatigue_data(&name, &text, base, file.fidelity, f)?),
        };
        Ok(Self {
            file,
            path: path.to_path_buf(),
            monotonic_scene,
            curves,
            fatigue,
            derived_bounds: None,
        })
    }
}

/// Stage 2 of a campaign file: its bounds, design, cyclic scene and fatigue data, checked.
///
/// Long because every stage-2 field of a campaign is checked with its own message.
fn fatigue_data(
    name: &str,
    text: &str,
    base: &Path,
    fidelity: Option<Preset>,
    f: &FatigueStage,
) -> Result<FatigueData, InputError> {
    let file_fidelity = fidelity;

    check_stage(name, text, "fatigue", &f.parameters, true)?;
    check_design(
        name,
        text,
        "fatigue",
        f.initial_points,
        f.infill_points,
        f.exploit_every,
        f.confirm_specimens,
    )?;
    if f.specimens == 0 || f.specimens > MAX_SPECIMENS {
        return Err(bad(
            name,
            text,
            "fatigue.specimens",
            f.specimens.to_string(),
            format!("1–{MAX_SPECIMENS}"),
        ));
    }
    if f.degradation.len() > MAX_CURVES {
        return Err(bad(
            name,
            text,
            "fatigue.degradation",
            format!("{} files", f.degradation.len()),
            format!("at most {MAX_CURVES} degradation files"),
        ));
    }
    for (weight, key) in [
        (f.sn_weight, "sn_weight"),
        (f.degradation_weight, "degradation_weight"),
    ] {
        if !(weight.is_finite() && (0.0..=1e6).contains(&weight)) {
            return Err(bad(
                name,
                text,
                &format!("fatigue.{key}"),
                weight.to_string(),
                "a weight in [0, 1e6]".into(),
            ));
        }
    }
    if let Some(cap) = f.life_cap
        && !(cap > 1.0 && cap.is_finite())
    {
        return Err(bad(
            name,
            text,
            "fatigue.life_cap",
            cap.to_string(),
            "a finite multiple of the longest lab life, > 1".into(),
        ));
    }
    if !(f.static_failure_cycles >= 0.0 && f.static_failure_cycles.is_finite()) {
        return Err(bad(
            name,
            text,
            "fatigue.static_failure_cycles",
            f.static_failure_cycles.to_string(),
            "a finite cycle count ≥ 0".into(),
        ));
    }
    let mut scene = Scene::load(&base.join(&f.scene))?;
    if !matches!(scene.file.test, TestSection::Cyclic(_)) || scene.file.fatigue.is_none() {
        return Err(bad(
            name,
            text,
            "fatigue.scene",
            f.scene.display().to_string(),
            "a cyclic scene with a [fatigue] section".into(),
        ));
    }
    check_bounds_in_scene(name, text, "fatigue", &f.parameters, &scene)?;
    if let Some(p) = f.fidelity.or(file_fidelity) {
        scene = scene.with_preset(p);
    }
    let (sn, static_failures): (Vec<SnPoint>, Vec<SnPoint>) = match &f.sn {
        Some(p) => {
            super::misfit::split_static_failures(read_sn(&base.join(p))?, f.static_failure_cycles)
        }
        None => (vec![], vec![]),
    };
    let degradation = f
        .degradation
        .iter()
        .map(|d| {
            if !(0.0 < d.stress_ratio && d.stress_ratio <= 1.0) {
                return Err(bad(
                    name,
                    text,
                    "fatigue.degradation.stress_ratio",
                    d.stress_ratio.to_string(),
                    "a stress ratio in (0, 1]".into(),
                ));
            }
            Ok((d.stress_ratio, read_degradation(&base.join(&d.file))?))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if sn.is_empty() && degradation.is_empty() {
        return Err(bad(
            name,
            text,
            "fatigue.sn",
            "none".into(),
            "an S–N file or at least one degradation curve".into(),
        ));
    }
    Ok(FatigueData {
        stage: f.clone(),
        scene,
        sn,
        static_failures,
        degradation,
    })
}

/// Most points of a stage's initial design, and most infill points: each is a DEM run per
/// packing, and the surrogate's cost grows with the cube of their number.
pub const MAX_POINTS: usize = 1000;

/// Most lab curve files of one kind a stage reads.
pub const MAX_CURVES: usize = 1000;

/// Most packings per point (calibration and confirmation).
pub const MAX_SPECIMENS: usize = 64;

/// The initial design must give the first surrogate enough points: 3 (the curve emulator's
/// minimum; a GP through 2 points has no shape to learn either), and at most [`MAX_POINTS`];
/// the infill, the exploitation interval and the confirmation packings are bounded too.
fn check_design(
    file: &str,
    text: &str,
    stage: &str,
    initial_points: Option<usize>,
    infill_points: usize,
    exploit_every: usize,
    confirm_specimens: usize,
) -> Result<(), InputError> {
    let field = |f: &str| format!("{stage}.{f}");
    if let Some(n) = initial_points
        && !(3..=MAX_POINTS).contains(&n)
    {
        return Err(bad(
            file,
            text,
            &field("initial_points"),
            n.to_string(),
            format!(
                "3 (the first surrogate is fitted to the initial design) to {MAX_POINTS} points"
            ),
        ));
    }
    if infill_points > MAX_POINTS {
        return Err(bad(
            file,
            text,
            &field("infill_points"),
            infill_points.to_string(),
            format!("0 to {MAX_POINTS} points"),
        ));
    }
    if exploit_every > MAX_POINTS {
        return Err(bad(
            file,
            text,
            &field("exploit_every"),
            exploit_every.to_string(),
            format!("0 (never) to {MAX_POINTS}"),
        ));
    }
    if confirm_specimens > MAX_SPECIMENS {
        return Err(bad(
            file,
            text,
            &field("confirm_specimens"),
            confirm_specimens.to_string(),
            format!("0 to {MAX_SPECIMENS} packings"),
        ));
    }
    Ok(())
}

/// Each bound of each parameter, set alone in the stage's scene, must satisfy the scene
/// loader's rule for the fields it sets (a dilation angle of 0 or an ω of 1 is refused here,
/// not found by a failed DEM run). Rules that tie several fields together are left to the
/// runs: a point that breaks one is recorded as failed.
fn check_bounds_in_scene(
    file: &str,
    text: &str,
    stage: &str,
    params: &[Parameter],
    scene: &Scene,
) -> Result<(), InputError> {
    for p in params {
        // Bounds left out are derived from the data later (`bounds.rs`).
        for bound in [p.lower, p.upper].into_iter().filter(|b| !b.is_nan()) {
            let mut f = scene.file.clone();
            for field in p.fields() {
                super::params::set(&mut f, field, bound);
            }
            if let Err(e) = crate::scene::validate_file(&f, file)
                && p.fields()
                    .any(|field| e.field.rsplit('.').next() == Some(field))
            {
                return Err(bad(
                    file,
                    text,
                    &format!("{stage}.parameters.{}", p.name),
                    format!("{}–{}", p.lower, p.upper),
                    format!("the bound {bound}: {} {}", e.field, e.allowed),
                ));
            }
        }
    }
    Ok(())
}

fn check_stage(
    file: &str,
    text: &str,
    stage: &str,
    params: &[Parameter],
    fatigue: bool,
) -> Result<(), InputError> {
    if params.is_empty() || params.len() > 8 {
        return Err(bad(
            file,
            text,
            &format!("{stage}.parameters"),
            params.len().to_string(),
            "1–8 free parameters".into(),
        ));
    }
    let mut seen: Vec<&str> = Vec::new();
    for p in params {
        p.check(fatigue).map_err(|why| {
            bad(
                file,
                text,
                &format!("{stage}.parameters.{}", p.name),
                format!("{}–{}", p.lower, p.upper),
                why,
            )
        })?;
        for f in p.fields() {
            if seen.contains(&f) {
                return Err(bad(
                    file,
                    text,
                    &format!("{stage}.parameters.{}", p.name),
                    f.to_string(),
                    format!("each scene field set by one parameter only (`{f}` is set twice)"),
                ));
            }
            seen.push(f);
        }
        if let Some(t) = p.truth
            && !(t.is_finite() && (p.lower.is_nan() || (p.lower..=p.upper).contains(&t)))
        {
            return Err(bad(
                file,
                text,
                &format!("{stage}.parameters.{}.truth", p.name),
                t.to_string(),
                format!("a value within the bounds {}–{}", p.lower, p.upper),
            ));
        }
    }
    Ok(())
}
