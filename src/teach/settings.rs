//! The one list of the run settings a command line gives over a map's (`Overrides` in
//! `experiment`): the flags, the shard identity, the printed command and the save all derive
//! from that struct, so a new setting is one field there (with its `#[arg]`), nothing more.

use super::config::{Ask, AttemptStarts, ProtocolVariant, SubgoalSource};
use crate::irl::optimal::Act;
use crate::irl::Solver;

/// A setting's value as its flag takes it (`--lr 0.5`, `--subgoals suggested`): what the merged
/// command line prints, and what tells two shards' settings apart.
pub trait FlagValue {
    /// The text after the flag name; parsing it with the flag gives the value back.
    fn flag_value(&self) -> String;
}

macro_rules! plain_flag_value {
    ($($t:ty),*) => {$(
        impl FlagValue for $t {
            fn flag_value(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
plain_flag_value!(usize, u32, u64);

impl FlagValue for f64 {
    /// Rust's shortest round-trip form, in exponent notation when very small or large
    /// (`1e-300`, not 300 digits); `-0` is written `0`.
    fn flag_value(&self) -> String {
        short_float(*self)
    }
}

pub use crate::world::limits::short_float;

macro_rules! value_enum_flag_value {
    ($($t:ty),*) => {$(
        impl FlagValue for $t {
            fn flag_value(&self) -> String {
                crate::choice::Choice::choice_name(*self).to_string()
            }
        }
    )*};
}
value_enum_flag_value!(AttemptStarts, ProtocolVariant, Solver, Act, Ask);

impl FlagValue for SubgoalSource {
    fn flag_value(&self) -> String {
        self.name()
    }
}

/// Parse `--subgoals` with [`SubgoalSource::parse`]; its message names the allowed forms.
///
/// Only the canonical spelling is taken (`every:3`, not `every:+3`, `every:03` or `every:3 `),
/// so the flag, results.json and the shard check all read one form; `every:K` and `jitter:R`
/// name their upper bound.
pub fn subgoals_flag(s: &str) -> Result<SubgoalSource, String> {
    let refuse = || {
        format!(
            "unknown star source `{s}`: use {} (K and R at most {}, written without spaces or signs)",
            crate::teach::config::SUBGOAL_FORMS,
            u32::MAX
        )
    };
    match SubgoalSource::parse(s) {
        Ok(source) if source.name() == s => Ok(source),
        _ => Err(refuse()),
    }
}

/// Define the settings struct: each field an `Option` with its `#[arg]` (the flag), plus
/// [`values`](Overrides::values) and [`each`](Overrides::each), which list every field, so
/// nothing that walks the settings can miss one.
macro_rules! run_settings {
    (
        $(#[$smeta:meta])*
        pub struct $name:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : Option<$ty:ty>, )*
        }
    ) => {
        $(#[$smeta])*
        pub struct $name {
            $( $(#[$fmeta])* pub $field: Option<$ty>, )*
        }

        impl $name {
            /// Every setting by its clap id (the field's name), with its value as the flag
            /// takes it when set.
            pub fn values(&self) -> Vec<(&'static str, Option<String>)> {
                vec![$(
                    (
                        stringify!($field),
                        self.$field.as_ref().map($crate::teach::settings::FlagValue::flag_value),
                    ),
                )*]
            }

            /// Each set setting alone, in the list's order (one `Overrides` per set field).
            pub fn each(&self) -> Vec<$name> {
                let mut all = Vec::new();
                $(
                    if self.$field.is_some() {
                        all.push($name { $field: self.$field, ..$name::default() });
                    }
                )*
                all
            }
        }
    };
}
pub(crate) use run_settings;

/// The long flag of every setting of `A`, by clap id, as `experiment` takes them.
#[cfg(feature = "cli")]
pub fn flag_names<A: clap::Args>() -> Vec<(String, String)> {
    A::augment_args(clap::Command::new("hiirl"))
        .get_arguments()
        .filter_map(|a| Some((a.get_id().to_string(), a.get_long()?.to_string())))
        .collect()
}

/// A clap parser of an integer flag in `lo..=hi`; clap's message gives the range.
#[cfg(feature = "cli")]
pub fn ranged<T>(lo: usize, hi: usize) -> clap::builder::RangedU64ValueParser<T>
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
    <T as TryFrom<u64>>::Error: std::fmt::Display,
{
    clap::builder::RangedU64ValueParser::<T>::new().range(lo as u64..=hi as u64)
}

/// Parse a float flag and check it with its `world::limits` check (the map's settings and the
/// saves use the same ones); `-0` reads as `0`. The lambda_min <= lambda check comes once both
/// are known.
pub fn float_flag(s: &str, check: impl Fn(f64) -> Result<(), String>) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    check(v)?;
    Ok(if v == 0.0 { 0.0 } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 28 LOW: `--subgoals` takes one spelling of each source, refusing the others
    /// alike, and says how large K may be.
    #[test]
    fn subgoal_sources_take_only_their_canonical_spelling() {
        assert_eq!(subgoals_flag("every:3"), Ok(SubgoalSource::Every(3)));
        assert_eq!(subgoals_flag("map"), Ok(SubgoalSource::Map));
        for bad in [
            "every:3 ", "every:+3", "every: 3", " every:3", "every:03", "map ", "every:0",
        ] {
            let e = subgoals_flag(bad).unwrap_err();
            assert!(e.contains("at most 4294967295"), "{bad}: {e}");
        }
    }

    #[test]
    fn floats_are_short_and_read_back() {
        for v in [1e-300, 0.5, 3.0, 0.1 + 0.2, 1e300, f64::MIN_POSITIVE, -0.0] {
            let t = short_float(v);
            assert!(t.len() < 30, "{t}");
            assert_eq!(t.parse::<f64>().unwrap(), v, "{t}");
        }
        assert_eq!(short_float(-0.0), "0");
        assert_eq!(short_float(3.0), "3");
        assert_eq!(short_float(1e-300), "1e-300");
    }
}
