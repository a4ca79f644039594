//! The settings of a run in words, so that a refused peer is told *which* settings differ, not
//! only that two digests do: every leaf of the resolved scenario and of the loop configuration
//! as a `key = value` pair ([`settings`]), sent by the controller side with its announce in
//! [`Control::Settings`] parts ([`parts`]) and compared by the plant side ([`differences`]).

use std::fmt;

use serde::Serialize;
use serde_json::Value;

use crate::engine::run::LoopConfig;
use crate::engine::session::control::Control;

/// One setting: its dotted path in the scenario (`environment.heading_deg`, `faults[0]`,
/// `loop.duration_us`) and its value as the user would write it (`90`, `obrc`, `none`).
pub type Setting = (String, String);

/// Prefix of the loop configuration's settings.
const LOOP: &str = "loop.";

/// Bytes of the settings (their JSON) in one [`Control::Settings`] part: what fits in one sample
/// beside postcard's variant, the part numbers and the length (at most 9 bytes).
const PART_LEN: usize = 240;

/// Every leaf of `what` (the resolved scenario, or the toy's name) and of `cfg`, by key within
/// each table; the watchdog `cfg.link_timeout` is local to each side and left out.
pub fn settings(what: &impl Serialize, cfg: &LoopConfig) -> Vec<Setting> {
    let mut out = Vec::new();
    if let Ok(v) = serde_json::to_value(what) {
        flatten("", &v, &mut out);
    }
    let loop_cfg = LoopSettings {
        plant_step_us: cfg.plant_step_us,
        controller_period_us: cfg.controller_period_us,
        sample_period_us: cfg.sample_period_us,
        duration_us: cfg.duration_us,
        seed: cfg.seed,
        sensor_link: &cfg.sensor_link,
        command_link: &cfg.command_link,
    };
    if let Ok(v) = serde_json::to_value(loop_cfg) {
        flatten(LOOP.trim_end_matches('.'), &v, &mut out);
    }
    out
}

/// What of [`LoopConfig`] both sides must agree on.
#[derive(Serialize)]
struct LoopSettings<'a> {
    plant_step_us: u64,
    controller_period_us: u64,
    sample_period_us: u64,
    duration_us: u64,
    seed: u64,
    sensor_link: &'a crate::engine::impair::ImpairConfig,
    command_link: &'a crate::engine::impair::ImpairConfig,
}

fn flatten(key: &str, v: &Value, out: &mut Vec<Setting>) {
    let join = |k: &str| if key.is_empty() { k.to_owned() } else { format!("{key}.{k}") };
    match v {
        Value::Object(m) => m.iter().for_each(|(k, v)| flatten(&join(k), v, out)),
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            a.iter().enumerate().for_each(|(i, v)| flatten(&format!("{key}[{i}]"), v, out));
        }
        Value::Array(a) if a.is_empty() => out.push((key.to_owned(), "none".into())),
        Value::Array(a) => {
            let items: Vec<String> = a.iter().map(scalar).collect();
            out.push((key.to_owned(), format!("[{}]", items.join(", "))));
        }
        other => {
            let k = if key.is_empty() { "scenario".to_owned() } else { key.to_owned() };
            out.push((k, scalar(other)));
        }
    }
}

/// A leaf as the user writes it: numbers without a trailing `.0`, strings unquoted.
fn scalar(v: &Value) -> String {
    match v {
        Value::Null => "none".into(),
        Value::String(s) => s.clone(),
        Value::Number(n) => {
            n.as_f64().filter(|_| n.is_f64()).map_or_else(|| n.to_string(), |x| x.to_string())
        }
        other => other.to_string(),
    }
}

/// The [`Control::Settings`] parts that carry `settings`.
pub fn parts(settings: &[Setting]) -> Vec<Control> {
    let bytes = serde_json::to_vec(settings).unwrap_or_default();
    let chunks: Vec<&[u8]> = bytes.chunks(PART_LEN).collect();
    let n = chunks.len() as u16;
    chunks
        .into_iter()
        .enumerate()
        .map(|(i, c)| Control::Settings { part: i as u16, parts: n, bytes: c.to_vec() })
        .collect()
}

/// The plant side's collection of the parts, as they arrive (each announce repeats them all).
#[derive(Debug, Default)]
pub struct Collected {
    parts: Vec<Option<Vec<u8>>>,
}

impl Collected {
    /// Keeps part `part` of `parts`; a new count starts over.
    pub fn take(&mut self, part: u16, parts: u16, bytes: Vec<u8>) {
        if self.parts.len() != usize::from(parts) {
            self.parts = vec![None; usize::from(parts)];
        }
        if let Some(slot) = self.parts.get_mut(usize::from(part)) {
            *slot = Some(bytes);
        }
    }

    /// The settings, once every part is in and they decode.
    pub fn settings(&self) -> Option<Vec<Setting>> {
        if self.parts.is_empty() {
            return None;
        }
        let mut bytes = Vec::new();
        for p in &self.parts {
            bytes.extend_from_slice(p.as_ref()?);
        }
        serde_json::from_slice(&bytes).ok()
    }
}

/// A setting the two sides disagree on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Difference {
    /// Its dotted path.
    pub key: String,
    /// The plant side's value (`absent` if it has none).
    pub plant: String,
    /// The controller side's value (`absent` if it has none).
    pub controller: String,
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: plant {}, controller {}", self.key, self.plant, self.controller)
    }
}

/// The settings that differ between the plant's and the controller's, in the plant's order (then
/// the controller's own). The loop configuration follows from the scenario, so its differences
/// are listed only when the scenarios agree (as for the toy, which has no scenario).
pub fn differences(plant: &[Setting], controller: &[Setting]) -> Vec<Difference> {
    let value = |list: &[Setting], key: &str| {
        list.iter().find(|(k, _)| k == key).map_or_else(|| "absent".to_owned(), |(_, v)| v.clone())
    };
    let mut keys: Vec<&str> = plant.iter().map(|(k, _)| k.as_str()).collect();
    for (k, _) in controller {
        if !keys.contains(&k.as_str()) {
            keys.push(k);
        }
    }
    let all: Vec<Difference> = keys
        .into_iter()
        .map(|k| Difference {
            key: k.to_owned(),
            plant: value(plant, k),
            controller: value(controller, k),
        })
        .filter(|d| d.plant != d.controller)
        .collect();
    let (looped, scenario): (Vec<Difference>, Vec<Difference>) =
        all.into_iter().partition(|d| d.key.starts_with(LOOP));
    if scenario.is_empty() { looped } else { scenario }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Env {
        heading_deg: f64,
        wind_heading_deg: Option<f64>,
        seed: u64,
        faults: Vec<String>,
        gains: [f64; 3],
    }

    fn env(heading_deg: f64, faults: &[&str]) -> Env {
        Env {
            heading_deg,
            wind_heading_deg: None,
            seed: 7,
            faults: faults.iter().map(|s| s.to_string()).collect(),
            gains: [1.0, 0.5, 2.0],
        }
    }

    #[test]
    fn leaves_read_as_the_user_writes_them() {
        let s = settings(&env(90.0, &["heading-freeze@5"]), &LoopConfig::default());
        let get = |k: &str| s.iter().find(|(key, _)| key == k).map(|(_, v)| v.as_str());
        assert_eq!(get("heading_deg"), Some("90"));
        assert_eq!(get("wind_heading_deg"), Some("none"));
        assert_eq!(get("seed"), Some("7"));
        assert_eq!(get("faults"), Some("[heading-freeze@5]"));
        assert_eq!(get("gains"), Some("[1, 0.5, 2]"));
        assert_eq!(get("loop.duration_us"), Some("60000000"));
        assert_eq!(get("loop.sensor_link.drop_prob"), Some("0"));
        assert!(get("loop.link_timeout").is_none(), "the watchdog is each side's own");
    }

    /// The parts carry the settings whole, in any order of arrival, and only once all are in.
    #[test]
    fn parts_reassemble_in_any_order() {
        let mut long = env(45.0, &[]);
        long.faults = (0..40).map(|k| format!("thruster-trip:{}@{k}", k % 6 + 1)).collect();
        let s = settings(&long, &LoopConfig::default());
        let parts = parts(&s);
        assert!(parts.len() > 2, "{}", parts.len());
        let mut buf = [0u8; protocol::MAX_FRAME_LEN];
        let mut c = Collected::default();
        for p in parts.iter().rev() {
            assert!(c.settings().is_none());
            let Control::Settings { part, parts, bytes } =
                Control::decode(p.encode(&mut buf).unwrap()).unwrap()
            else {
                panic!("not a settings part")
            };
            c.take(part, parts, bytes);
        }
        assert_eq!(c.settings().unwrap(), s);
    }

    #[test]
    fn differences_name_the_settings_and_both_values() {
        let cfg = LoopConfig::default();
        let plant = settings(&env(90.0, &[]), &cfg);
        let ctrl = settings(&env(45.0, &["posref-jump:5@10"]), &LoopConfig { seed: 3, ..cfg });
        let d: Vec<String> = differences(&plant, &ctrl).iter().map(|d| d.to_string()).collect();
        assert_eq!(
            d,
            [
                "faults: plant none, controller [posref-jump:5@10]",
                "heading_deg: plant 90, controller 45"
            ]
        );
        // The loop's differences only when the scenarios agree.
        let ctrl = settings(&env(90.0, &[]), &LoopConfig { seed: 3, ..LoopConfig::default() });
        let d: Vec<String> = differences(&plant, &ctrl).iter().map(|d| d.to_string()).collect();
        assert_eq!(d, ["loop.seed: plant 0, controller 3"]);
        assert!(differences(&plant, &plant).is_empty());
        let d = differences(&plant, &plant[1..]);
        assert_eq!(d[0].to_string(), "faults: plant none, controller absent");
    }
}
