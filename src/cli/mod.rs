//! The command line, and the only place that knows clap: one module per
//! command family, each turning its raw arguments into the option structs of
//! the library and calling it (docs/cli.md). The binaries parse, then hand
//! each subcommand to its function here.
//!
//! - [`sim`]: `slope-sim record` and `slope-sim prepare`.
//! - [`study`]: `slope-sim study paper|sensitivity|accuracy|job|collect`.
//! - [`soil_rule`]: `slope-sim study soil-rule`.
//! - [`records`]: the flags of every study's records (`--records`, `--deadline`, ...).
//! - [`trajectory`]: `slope-sim study trajectory`.
//! - [`mod@bench`]: `slope-sim bench`.
//! - [`replay`]: `slope-topo info|verify|recover`.
//! - [`topo`]: `slope-topo ph`.
//! - [`kinematics`]: `slope-topo kinematics`.
//! - [`analyze`]: `slope-topo analyze`.
//! - [`export`]: `slope-topo export`.
//! - [`viz`]: `slope-topo export-viz` and the viewer flags of `record`.

pub mod analyze;
pub mod bench;
pub mod export;
pub mod kinematics;
pub mod records;
pub mod replay;
pub mod sim;
pub mod soil_rule;
pub mod study;
pub mod topo;
pub mod trajectory;
pub mod viz;

/// `clap::ValueEnum` for a library enum (the library stays free of clap):
/// each variant's name on the command line and its line in `--help`.
macro_rules! value_enum {
    ($ty:ty { $($variant:ident => $name:literal, $help:literal;)+ }) => {
        impl clap::ValueEnum for $ty {
            fn value_variants<'a>() -> &'a [Self] {
                &[$(<$ty>::$variant),+]
            }

            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(match self {
                    $(<$ty>::$variant => clap::builder::PossibleValue::new($name).help($help),)+
                })
            }
        }
    };
}
use value_enum;
