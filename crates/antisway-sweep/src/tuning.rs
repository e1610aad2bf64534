//! Which of a controller's parameters [`optimize`](crate::optimize) tunes, named by their
//! dotted path in the controller file (`pid.kp`, `fuzzy.correction_gains.0`).
//!
//! [`optimize`](crate::optimize::optimize) itself only sees a vector of positive numbers; this
//! module turns an `optimize.tune` list into that vector for a real controller and back into a
//! controller: it checks the names against the controller's kind (a misspelt or unused one is
//! refused with the fix, not tuned without effect), reads their start values, and writes
//! candidate values into a copy of the controller's config. The paths are those of the
//! controller's TOML form, so a name is written exactly as in a controller file.

use antisway_control::{ControllerConfig, ControllerKind};

/// The parameters tuned when `optimize.tune` names none, by controller kind: the base gains,
/// the fuzzy input and output scaling, and the feedforward weight.
pub fn default_tuned(kind: ControllerKind) -> Vec<&'static str> {
    let pid = ["pid.kp", "pid.ki", "pid.kd"];
    let fuzzy = [
        "fuzzy.error_gain",
        "fuzzy.error_rate_gain",
        "fuzzy.correction_gains.0",
        "fuzzy.correction_gains.1",
        "fuzzy.correction_gains.2",
    ];
    match kind {
        ControllerKind::None => vec![],
        ControllerKind::Pid => pid.to_vec(),
        ControllerKind::FuzzyPid => pid.iter().chain(&fuzzy).copied().collect(),
        ControllerKind::FeedforwardFuzzyPid => pid
            .iter()
            .chain(&fuzzy)
            .chain(&["feedforward.gain"])
            .copied()
            .collect(),
        ControllerKind::Adrc => vec!["adrc.controller_bandwidth", "adrc.observer_bandwidth"],
    }
}

/// The parameters to tune for `config`: `listed` (the spec's `optimize.tune`), or
/// [`default_tuned`] when it is empty, each checked to be a continuous parameter of this
/// controller that it reads, with their start values in `config`. The error names
/// `optimize.tune` and says what to write instead.
pub fn tuned_parameters(
    config: &ControllerConfig,
    listed: &[String],
) -> Result<(Vec<String>, Vec<f64>), String> {
    let kind = config.kind;
    let names: Vec<String> = if listed.is_empty() {
        default_tuned(kind).into_iter().map(String::from).collect()
    } else {
        listed.to_vec()
    };
    if let Some(twice) = names
        .iter()
        .enumerate()
        .find_map(|(i, n)| names[..i].contains(n).then_some(n))
    {
        return Err(format!(
            "`optimize.tune`: `{twice}` is listed twice; list each parameter once"
        ));
    }
    if names.is_empty() {
        return Err(format!(
            "`optimize.tune`: the `{}` controller has nothing to tune",
            kind.name()
        ));
    }
    let used = kind.sections();
    for n in &names {
        let section = n.split('.').next().unwrap_or("");
        if !used.contains(&section) {
            return Err(format!(
                "`optimize.tune`: `{n}` has no effect on a `{}` controller (it uses the sections: {})",
                kind.name(),
                if used.is_empty() { "none".to_string() } else { used.join(", ") }
            ));
        }
    }
    // The fuzzy input domains must equal the rule base's input ranges (a schedule is refused
    // otherwise), so a candidate with other domains could never run: their scaling is tuned
    // through the gains in front of them.
    if let Some(n) = names
        .iter()
        .find(|n| n.starts_with("fuzzy.error_range") || n.starts_with("fuzzy.error_rate_range"))
    {
        return Err(format!(
            "`optimize.tune`: `{n}` cannot be tuned: the fuzzy input domains must equal the rule base's input ranges; tune fuzzy.error_gain / fuzzy.error_rate_gain, which scale e and ec into them"
        ));
    }
    let initial = names
        .iter()
        .map(|n| get_parameter(config, n))
        .collect::<Result<Vec<f64>, String>>()?;
    Ok((names, initial))
}

fn lookup<'a>(t: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    path.split('.').try_fold(t, |v, key| match v {
        toml::Value::Table(m) => m.get(key),
        toml::Value::Array(a) => a.get(key.parse::<usize>().ok()?),
        _ => None,
    })
}

fn lookup_mut<'a>(t: &'a mut toml::Value, path: &str) -> Option<&'a mut toml::Value> {
    path.split('.').try_fold(t, |v, key| match v {
        toml::Value::Table(m) => m.get_mut(key),
        toml::Value::Array(a) => a.get_mut(key.parse::<usize>().ok()?),
        _ => None,
    })
}

/// Reads a numeric controller parameter by its dotted path (`pid.kp`,
/// `fuzzy.correction_gains.0`).
pub fn get_parameter(config: &ControllerConfig, path: &str) -> Result<f64, String> {
    let v = toml::Value::try_from(config).map_err(|e| e.to_string())?;
    match lookup(&v, path) {
        Some(toml::Value::Float(x)) => Ok(*x),
        Some(toml::Value::Integer(i)) => Err(format!(
            "`optimize.tune`: controller parameter `{path}` is a whole number ({i}), not a continuous one; optimize tunes continuous parameters — set it in the controller file instead"
        )),
        Some(_) => Err(format!(
            "`optimize.tune`: controller parameter `{path}` is not a number"
        )),
        None => Err(format!(
            "`optimize.tune`: the `{}` controller has no parameter `{path}` (write it as in the controller file, e.g. pid.kp or fuzzy.correction_gains.0)",
            config.kind.name()
        )),
    }
}

/// A copy of `config` with the parameters at `paths` set to `values`.
pub fn with_parameters(
    config: &ControllerConfig,
    paths: &[String],
    values: &[f64],
) -> Result<ControllerConfig, String> {
    let mut v = toml::Value::try_from(config).map_err(|e| e.to_string())?;
    for (p, x) in paths.iter().zip(values) {
        let slot = lookup_mut(&mut v, p).ok_or_else(|| format!("no controller parameter `{p}`"))?;
        *slot = toml::Value::Float(*x);
    }
    v.try_into().map_err(|e: toml::de::Error| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pid() -> ControllerConfig {
        ControllerConfig::of_kind(ControllerKind::Pid)
    }

    #[test]
    fn an_empty_list_tunes_the_kinds_defaults_from_the_configs_values() {
        let config = pid();
        let (names, initial) = tuned_parameters(&config, &[]).unwrap();
        assert_eq!(names, ["pid.kp", "pid.ki", "pid.kd"]);
        assert_eq!(initial, [config.pid.kp, config.pid.ki, config.pid.kd]);
    }

    #[test]
    fn every_default_is_a_continuous_parameter_of_its_kind() {
        for kind in ControllerKind::ALL
            .into_iter()
            .filter(|k| *k != ControllerKind::None)
        {
            let config = ControllerConfig::of_kind(kind);
            let (names, initial) =
                tuned_parameters(&config, &[]).unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
            assert_eq!(names.len(), default_tuned(kind).len());
            assert!(initial.iter().all(|x| x.is_finite()), "{initial:?}");
        }
    }

    #[test]
    fn bad_names_are_refused_with_the_fix() {
        let config = pid();
        let refused = |listed: &[&str], says: &str| {
            let listed: Vec<String> = listed.iter().map(|s| s.to_string()).collect();
            let e = tuned_parameters(&config, &listed).unwrap_err();
            assert!(e.contains(says), "{listed:?}: {e}");
        };
        refused(&["pid.kp", "pid.kp"], "listed twice");
        refused(&["fuzzy.error_gain"], "has no effect on a `pid` controller");
        refused(&["pid.kq"], "has no parameter `pid.kq`");
        let e = tuned_parameters(&ControllerConfig::of_kind(ControllerKind::None), &[]);
        assert!(e.unwrap_err().contains("nothing to tune"));
        let fuzzy = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
        let e = tuned_parameters(&fuzzy, &["fuzzy.error_range.0".to_string()]).unwrap_err();
        assert!(e.contains("input domains"), "{e}");
    }

    #[test]
    fn written_values_read_back() {
        let names = vec!["pid.kd".to_string(), "pid.kp".to_string()];
        let tuned = with_parameters(&pid(), &names, &[0.25, 1.5]).unwrap();
        assert_eq!(tuned.pid.kd, 0.25);
        assert_eq!(get_parameter(&tuned, "pid.kp").unwrap(), 1.5);
        assert_eq!(tuned.pid.ki, pid().pid.ki);
        assert!(with_parameters(&pid(), &["pid.kq".to_string()], &[1.0]).is_err());
    }
}
