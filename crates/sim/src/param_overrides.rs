//! Parameter overrides: a JSON table of values merged into a parameter set (a vehicle's, in
//! the schema of its TOML presets), as the Python `QuarterCar(**overrides)` and
//! `FullCar(**overrides)` take them. Nested tables merge key by key; unknown keys are errors.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// An override that does not fit the parameter set.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// A key the parameter set does not have.
    #[error("unknown vehicle parameter {path:?} (known here: {known:?})")]
    Unknown {
        /// Dotted path of the key, e.g. `suspension.spring`.
        path: String,
        /// The keys of the table it was looked up in.
        known: Vec<String>,
    },
    /// The parameter set has no JSON form.
    #[error("{0}")]
    Serialize(serde_json::Error),
    /// The merged values do not make a parameter set (e.g. a text for a number).
    #[error("invalid vehicle parameters: {0}")]
    Invalid(serde_json::Error),
}

/// Merges `over` into `base` (recursively for tables; anything else replaces the value);
/// `path` is the dotted path of `base` for error messages (empty at the top).
///
/// # Errors
/// [`OverrideError::Unknown`] for a key of `over` that `base` lacks; `base` may then be
/// partly merged.
pub fn merge(base: &mut Value, over: &Value, path: &str) -> Result<(), OverrideError> {
    let (Some(b), Some(o)) = (base.as_object_mut(), over.as_object()) else {
        *base = over.clone();
        return Ok(());
    };
    for (k, v) in o {
        let here = if path.is_empty() {
            k.clone()
        } else {
            format!("{path}.{k}")
        };
        match b.get_mut(k) {
            None => {
                let known: Vec<String> = b.keys().cloned().collect();
                return Err(OverrideError::Unknown { path: here, known });
            }
            Some(slot) if slot.is_object() && v.is_object() => merge(slot, v, &here)?,
            Some(slot) => *slot = v.clone(),
        }
    }
    Ok(())
}

/// `base` with `overrides` (a JSON table in the parameter set's schema) merged in.
///
/// # Errors
/// An unknown key ([`OverrideError::Unknown`]) or values that do not fit the schema
/// ([`OverrideError::Invalid`]).
pub fn with_overrides<T: Serialize + DeserializeOwned>(
    base: T,
    overrides: &Value,
) -> Result<T, OverrideError> {
    let mut v = serde_json::to_value(&base).map_err(OverrideError::Serialize)?;
    merge(&mut v, overrides, "")?;
    serde_json::from_value(v).map_err(OverrideError::Invalid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use vehicle_dyn::QuarterCarParams;

    #[test]
    fn nested_tables_merge_key_by_key() {
        let base = QuarterCarParams::default();
        let p = with_overrides(
            base.clone(),
            &json!({"sprung_mass_kg": 1000.0, "suspension": {"motion_ratio": 0.5}}),
        )
        .unwrap();
        assert_eq!(p.sprung_mass_kg, 1000.0);
        assert_eq!(p.suspension.motion_ratio, 0.5);
        assert_eq!(p.unsprung_mass_kg, base.unsprung_mass_kg);
        assert_eq!(
            p.suspension.spring_strut_n_per_m,
            base.suspension.spring_strut_n_per_m
        );
        assert_eq!(with_overrides(base.clone(), &json!({})).unwrap(), base);
    }

    #[test]
    fn unknown_keys_are_named_with_their_path() {
        let mut v = json!({"a": 1, "t": {"x": 1, "y": 2}});
        let e = merge(&mut v, &json!({"t": {"z": 3}}), "").unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown vehicle parameter \"t.z\" (known here: [\"x\", \"y\"])"
        );
        let e = with_overrides(QuarterCarParams::default(), &json!({"sprung_mass": 1.0}));
        assert!(
            e.unwrap_err()
                .to_string()
                .starts_with("unknown vehicle parameter \"sprung_mass\" (known here: [")
        );
    }

    #[test]
    fn a_table_or_value_replaces_whatever_is_there() {
        let mut v = json!({"a": 1, "t": {"x": 1}});
        merge(&mut v, &json!({"a": {"b": 2}, "t": 5}), "").unwrap();
        assert_eq!(v, json!({"a": {"b": 2}, "t": 5}));
        let e = with_overrides(
            QuarterCarParams::default(),
            &json!({"sprung_mass_kg": "heavy"}),
        );
        assert!(
            e.unwrap_err()
                .to_string()
                .starts_with("invalid vehicle parameters: "),
        );
    }
}
