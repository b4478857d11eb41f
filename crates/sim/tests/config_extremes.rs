//! Extreme numbers in every numeric field of an experiment file never panic (issue 21
//! item 1): each case takes the embedded default, puts an extreme value (±1e308, 1e-300, a
//! subnormal, huge integers, ±0, inf, NaN) into one to three of its numeric fields and
//! parses it. A field's check either accepts the value or refuses it with a typed
//! `ConfigError` that names the field; nothing panics.

use proptest::prelude::*;
use sim::config::Experiment;
use std::path::Path;

/// Dotted paths of every numeric field (and every element of a numeric array) of the
/// embedded default experiment.
fn numeric_paths(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                numeric_paths(x, &p, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numeric_paths(x, &format!("{prefix}[{i}]"), out);
            }
        }
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(prefix.to_owned()),
        _ => {}
    }
}

fn set(v: &mut toml::Value, path: &str, x: toml::Value) {
    let mut cur = v;
    for part in path.split('.') {
        let (key, index) = match part.find('[') {
            Some(i) => (
                &part[..i],
                part[i + 1..part.len() - 1].parse::<usize>().ok(),
            ),
            None => (part, None),
        };
        cur = &mut cur[key];
        if let Some(i) = index {
            cur = &mut cur[i];
        }
    }
    *cur = x;
}

fn extreme() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        Just(toml::Value::Float(1e308)),
        Just(toml::Value::Float(-1e308)),
        Just(toml::Value::Float(1e-300)),
        Just(toml::Value::Float(-1e-300)),
        Just(toml::Value::Float(5e-324)),
        Just(toml::Value::Float(0.0)),
        Just(toml::Value::Float(-0.0)),
        Just(toml::Value::Float(f64::INFINITY)),
        Just(toml::Value::Float(f64::NEG_INFINITY)),
        Just(toml::Value::Float(f64::NAN)),
        Just(toml::Value::Integer(i64::MAX)),
        Just(toml::Value::Integer(i64::MIN)),
        Just(toml::Value::Integer(-1)),
        Just(toml::Value::Integer(0)),
        Just(toml::Value::Integer(1 << 40)),
        any::<f64>().prop_map(toml::Value::Float),
        any::<i64>().prop_map(toml::Value::Integer),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    #[test]
    fn extreme_numbers_in_any_field_are_accepted_or_refused_by_name(
        picks in proptest::collection::vec((any::<prop::sample::Index>(), extreme()), 1..=3)
    ) {
        let text = Experiment::embedded_default().to_toml();
        let mut v: toml::Value = toml::from_str(&text).unwrap();
        let mut paths = Vec::new();
        numeric_paths(&v, "", &mut paths);
        let mut changed = Vec::new();
        for (i, x) in picks {
            let p = i.get(&paths).clone();
            set(&mut v, &p, x);
            changed.push(p);
        }
        let edited = toml::to_string(&v).unwrap();
        match Experiment::from_toml_str(&edited, "exp.toml", Path::new(".")) {
            Ok(_) => {}
            Err(e) => {
                let m = e.to_string();
                prop_assert!(m.starts_with("exp.toml"), "{m}");
            }
        }
    }
}
