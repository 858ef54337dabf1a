//! The plan of a run's baseline (`[run] baseline = "passive"`): the same launch file, track,
//! seed, speed, timing and recorder options, with the reference suspension in place of the
//! semi-active one.
//!
//! **Passive.** Every damper node gets `model = "passive"` (the paper's fitted passive
//! secondary vertical damper, docs/vehicle-model.md §2.4) and keeps only its node options
//! (`active`, `failsafe_after_ticks`, `failsafe_command`): the MR model's keys mean nothing to
//! the passive law. Every controller node gets `strategy = "passive"` and nothing else. The
//! baseline plan has no `baseline` itself, so it runs once. Each kind's crate says what its
//! passive baseline is ([`railcosim_runtime::NodeType::passive_baseline`]).

use crate::error::LaunchError;
use crate::file::Baseline;
use crate::plan::LaunchPlan;

impl LaunchPlan {
    /// The baseline this plan asks for, as a plan of its own (`None` without `baseline`).
    pub fn baseline_plan(&self) -> Result<Option<LaunchPlan>, LaunchError> {
        let which = match self.launch.run.baseline {
            None | Some(Baseline::None) => return Ok(None),
            Some(b) => b,
        };
        let mut doc: toml::Table = toml::from_str(&self.resolved_toml)
            .map_err(|e| LaunchError::file(&self.file, format!("not valid TOML: {e}")))?;
        if let Some(run) = doc.get_mut("run").and_then(|r| r.as_table_mut()) {
            run.remove("baseline");
        }
        let nodes = doc.get_mut("nodes").and_then(|n| n.as_table_mut());
        for (name, sec) in nodes.into_iter().flatten() {
            let Some(kind) = self.node(name).map(|n| n.kind) else {
                continue;
            };
            let Some(sec) = sec.as_table_mut() else {
                continue;
            };
            let config = sec
                .entry("config")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let Some(config) = config.as_table_mut() else {
                continue;
            };
            match which {
                Baseline::Passive => kind.passive_baseline(config),
                Baseline::None => {}
            }
        }
        let text = toml::to_string(&doc)
            .map_err(|e| LaunchError::file(&self.file, format!("cannot re-serialise: {e}")))?;
        LaunchPlan::from_text(&self.file, &text, &[]).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::NodeConfig;

    /// The shipped main job, with MR and controller keys the passive baseline must drop.
    const MR: &str = include_str!("../../../launch/vehicle-mr.toml");
    const SETS: [&str; 5] = [
        "seed=7",
        "damper.scale=5.0",
        "damper.failsafe_after_ticks=9",
        "controller.strategy=skyhook-continuous",
        "controller.c_sky=1000.0",
    ];

    fn plan(extra: &[&str]) -> Result<LaunchPlan, LaunchError> {
        let sets: Vec<String> = SETS.iter().chain(extra).map(|s| s.to_string()).collect();
        LaunchPlan::from_text("vehicle-mr.toml", MR, &sets)
    }

    #[test]
    fn passive_baseline_swaps_only_damper_and_controller() {
        let plan = plan(&[]).unwrap();
        assert_eq!(plan.launch.run.baseline, Some(Baseline::Passive));
        let b = plan.baseline_plan().unwrap().unwrap();
        assert_eq!(b.launch.run.baseline, None);
        assert_eq!(b.launch.run.seed, 7);
        assert_eq!(b.launch.run.speed_kmh, plan.launch.run.speed_kmh);
        assert_eq!(b.launch.run.duration, plan.launch.run.duration);
        let Some(NodeConfig::Damper(d)) = b.node("damper").map(|n| n.config.clone()) else {
            panic!("no damper");
        };
        assert!(matches!(
            d.model,
            railcosim_damper::DamperModelConfig::Passive { .. }
        ));
        assert_eq!(d.options.failsafe_after_ticks, Some(9));
        let Some(NodeConfig::Controller(c)) = b.node("controller").map(|n| n.config.clone()) else {
            panic!("no controller");
        };
        assert_eq!(c, railcosim_controller::StrategyConfig::default());
    }

    #[test]
    fn no_baseline_no_plan() {
        let text = MR.replace("baseline = \"passive\"", "");
        let plan = LaunchPlan::from_text("vehicle-mr.toml", &text, &[]).unwrap();
        assert_eq!(plan.launch.run.baseline, None);
        assert!(plan.baseline_plan().unwrap().is_none());
    }

    #[test]
    fn baseline_none_switches_it_off() {
        let plan = plan(&["run.baseline=none"]).unwrap();
        assert!(plan.baseline_plan().unwrap().is_none());
    }

    #[test]
    fn a_bad_baseline_is_named() {
        let e = plan(&["run.baseline=pasive"]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("run.baseline"), "{msg}");
        assert!(msg.contains("pasive") && msg.contains("passive"), "{msg}");
    }
}
