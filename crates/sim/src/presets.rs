//! `ridectl presets`: the vehicle, damper and road presets with their key values.

use crate::config::{FULL_CAR_PRESETS, QUARTER_CAR_PRESETS};
use mr_damper::DamperModel;
use std::fmt::Write;
use vehicle_dyn::{FullCarParams, QuarterCarParams};

/// A printable list of every preset.
#[must_use]
pub fn describe() -> String {
    let mut s = String::from("full-car presets (vehicle.model = \"full-car\"):\n");
    for name in FULL_CAR_PRESETS {
        let Some(p) = FullCarParams::preset(name) else {
            continue;
        };
        let _ = writeln!(
            s,
            "  {name:<22} sprung {:.0} kg, Iyy {:.0} kg·m², Ixx {:.0} kg·m², wheelbase {:.2} m, front/rear wheel rate {:.0}/{:.0} N/m{}",
            p.sprung_mass_kg,
            p.pitch_inertia_kgm2,
            p.roll_inertia_kgm2,
            p.wheelbase_m(),
            p.front.suspension.wheel_rate_n_per_m(),
            p.rear.suspension.wheel_rate_n_per_m(),
            if name == "hmmwv-modified" {
                "  [default]"
            } else {
                ""
            }
        );
    }
    s.push_str("\nquarter-car presets (vehicle.model = \"quarter-car\"):\n");
    for name in QUARTER_CAR_PRESETS {
        let Some(p) = QuarterCarParams::preset(name) else {
            continue;
        };
        let _ = writeln!(
            s,
            "  {name:<22} sprung {:.1} kg, unsprung {:.1} kg, wheel rate {:.0} N/m, tire {:.0} N/m",
            p.sprung_mass_kg,
            p.unsprung_mass_kg,
            p.suspension.wheel_rate_n_per_m(),
            p.tire.stiffness_n_per_m
        );
    }
    let d = mr_damper::presets::hmmwv_bidirectional();
    let (lo, hi) = d.current_limits();
    let (flo, fhi) = d.yield_force_range_n();
    let _ = writeln!(
        s,
        "\nMR damper (actuator.kind = \"mr-damper\", bgpc):\n  hmmwv-bidirectional    permanent magnet + coil, MRF-132DG, current {lo} … {hi} A, yield force {flo:.0} … {fhi:.0} N"
    );
    s.push_str("\nroads:\n");
    for (name, what) in crate::roads::BUILTIN_DESCRIPTIONS {
        let _ = writeln!(s, "  {name:<22} {what}");
    }
    s.push_str("\ncontrollers: ");
    let names: Vec<&str> = crate::config::ControllerKind::ALL
        .iter()
        .map(|c| c.name())
        .collect();
    s.push_str(&names.join(", "));
    s.push('\n');
    s
}
