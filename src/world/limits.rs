//! The allowed ranges of every teaching and training setting and the size limits of a map file,
//! in one place, so the map loader, the command line and the save loader refuse the same values.
//!
//! Each `check_*` function returns `Ok(())` or a sentence naming the setting, the value and the
//! allowed range, e.g. `gamma = 1 is out of range: it must be greater than 0 and less than 1`.
//! The sentence has no path or flag in it, so each caller can put it after its own place
//! (`path:line:col: `, clap's `invalid value` line, a save's path).

/// Largest map file read, in bytes (4 MiB; the bundled 256x256 parking map is about 70 KiB).
pub const MAX_MAP_BYTES: u64 = 4 * 1024 * 1024;
/// The largest saved-session file read (a parking session with its map inside is about 1 MiB).
pub const MAX_SESSION_BYTES: u64 = 64 * 1024 * 1024;
/// Most rows and most columns of a grid.
pub const MAX_GRID_SIDE: usize = 256;
/// Most pixel rows and most pixel columns of a parking raster (the paper's lot is 256x256).
pub const MAX_RASTER_SIDE: usize = 256;
/// Most states of a world: four headings on every pixel of the largest raster.
pub const MAX_STATES: usize = 4 * MAX_RASTER_SIDE * MAX_RASTER_SIDE;
/// Most places in each of `subgoals`, `test_starts` and `train_starts`.
pub const MAX_PLACES: usize = 1024;
/// Most actions an MDP may have (a table map's row, an MDP from Python): the planner keeps a
/// bit per action that stays put in one `u32`.
pub const MAX_ACTIONS: usize = 32;
/// Most characters of a map's `name`.
pub const MAX_NAME_CHARS: usize = 64;
/// The characters a name may not hold, as inclusive ranges: every Default_Ignorable_Code_Point
/// (DerivedCoreProperties.txt), every Bidi_Control (PropList.txt) and every character of the
/// general categories Cf, Zl and Zp (UnicodeData.txt), of Unicode 15.0, merged. Each prints
/// as nothing, or reorders or breaks what is printed after it (`evil\u{202e}gnp.ron` shows as
/// `evilnor.png`), so two names that look alike could differ. Made by
/// `docs/tools/hidden_chars.py` from those files (Debian's unicode-data package).
const HIDDEN: [(u32, u32); 25] = [
    (0xAD, 0xAD),
    (0x34F, 0x34F),
    (0x600, 0x605),
    (0x61C, 0x61C),
    (0x6DD, 0x6DD),
    (0x70F, 0x70F),
    (0x890, 0x891),
    (0x8E2, 0x8E2),
    (0x115F, 0x1160),
    (0x17B4, 0x17B5),
    (0x180B, 0x180F),
    (0x200B, 0x200F),
    (0x2028, 0x202E),
    (0x2060, 0x206F),
    (0x3164, 0x3164),
    (0xFE00, 0xFE0F),
    (0xFEFF, 0xFEFF),
    (0xFFA0, 0xFFA0),
    (0xFFF0, 0xFFFB),
    (0x110BD, 0x110BD),
    (0x110CD, 0x110CD),
    (0x13430, 0x1343F),
    (0x1BCA0, 0x1BCA3),
    (0x1D173, 0x1D17A),
    (0xE0000, 0xE0FFF),
];

/// Whether `c` is an invisible formatting character a name may not hold (`HIDDEN`): the
/// bidirectional controls, the zero-width and other default-ignorable characters (soft hyphen,
/// combining grapheme joiner, Hangul fillers, variation selectors, tags), the line and
/// paragraph separators and the other format characters.
pub fn is_hidden_format(c: char) -> bool {
    let c = u32::from(c);
    HIDDEN
        .binary_search_by(|&(lo, hi)| {
            if hi < c {
                std::cmp::Ordering::Less
            } else if lo > c {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        })
        .is_ok()
}

/// What kind of invisible character `c` (one [`is_hidden_format`] refuses) is, in words.
fn hidden_kind(c: char) -> &'static str {
    match c {
        '\u{061C}'
        | '\u{200E}'
        | '\u{200F}'
        | '\u{202A}'..='\u{202E}'
        | '\u{2066}'..='\u{2069}' => "a bidirectional control",
        '\u{200B}'..='\u{200D}' | '\u{FEFF}' | '\u{2060}' => "a zero-width character",
        '\u{2028}' | '\u{2029}' => "a line or paragraph separator",
        _ => "an invisible formatting character",
    }
}

/// The first invisible formatting character of a name ([`is_hidden_format`]) and its index in
/// characters, as the sentence that refuses it: `None` when there is none.
pub fn hidden_format_in(name: &str) -> Option<(usize, String)> {
    let (i, c) = name
        .chars()
        .enumerate()
        .find(|&(_, c)| is_hidden_format(c))?;
    Some((
        i,
        format!(
            "contains U+{:04X}, {}, at character {}; invisible formatting characters are not allowed in a name (they change how it prints)",
            u32::from(c),
            hidden_kind(c),
            i + 1
        ),
    ))
}

/// Most characters of a map's `description`.
pub const MAX_DESCRIPTION_CHARS: usize = 1000;

/// Largest `step_thr` (extra steps beyond the optimum before the agent struggles).
pub const MAX_STEP_THR: u32 = 10_000;
/// Fewest training iterations per round.
pub const MIN_ITERS: usize = 1;
/// Most training iterations per round.
pub const MAX_ITERS: usize = 100_000;

/// Most terrain classes of a grid map.
pub const MAX_TERRAIN_CLASSES: usize = 32;
/// Largest entry cost of a terrain class (and largest `cost_thr`): sums of a few thousand
/// such costs stay exact in `f64`.
pub const MAX_COST: f64 = 1e6;
/// The default `cost_thr`: extra cost beyond the optimum before a subtask attempt struggles.
pub const DEFAULT_COST_THR: f64 = 3.0;

/// `v` as the shortest text that reads back to it, exponent notation past 1e16 or below 1e-5
/// (`1e-300`, `0.5`, `3`), never 300 digits; `-0` is `0`.
pub fn short_float(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let text = format!("{v:?}");
    text.strip_suffix(".0").map(str::to_string).unwrap_or(text)
}

/// Smallest entry cost of a terrain class. The expert follows the cost-to-go downhill, which
/// needs each step's cost to show in the sum it is added to: a path costs at most
/// [`MAX_COST`] x the largest map's states (about 1e11), where f64's spacing is about 2e-5, so a
/// cost of 1e-3 still counts, and one of 1e-300 would be lost.
pub const MIN_COST: f64 = 1e-3;

/// A terrain class's entry cost must be finite, from [`MIN_COST`] to [`MAX_COST`].
pub fn check_terrain_cost(v: f64) -> Result<(), String> {
    if v.is_finite() && (MIN_COST..=MAX_COST).contains(&v) {
        Ok(())
    } else {
        Err(format!(
            "cost = {} is out of range: it must be a finite number from {MIN_COST} to {MAX_COST}{}",
            short_float(v),
            if !v.is_finite() {
                ""
            } else if v > MAX_COST {
                " (a larger one would make a path's total too large to add up exactly)"
            } else {
                " (a smaller cost is lost in the rounding of a path's total, and the expert could not plan on it)"
            }
        ))
    }
}

/// `cost_thr` must be finite, from 0 to [`MAX_COST`].
pub fn check_cost_thr(v: f64) -> Result<(), String> {
    if v.is_finite() && (0.0..=MAX_COST).contains(&v) {
        Ok(())
    } else {
        Err(format!(
            "cost_thr = {} is out of range: it must be a finite number from 0 to {MAX_COST}",
            short_float(v)
        ))
    }
}

/// Largest `subgoal_tolerance` on a grid, in cells (a radius of 4 is a 9x9 square).
pub const MAX_GRID_SUBGOAL_TOLERANCE: u32 = 4;
/// Largest `subgoal_tolerance` on the parking lot, in summed corner px.
pub const MAX_PARKING_SUBGOAL_TOLERANCE: u32 = 100;

/// `subgoal_tolerance` must be at most [`MAX_GRID_SUBGOAL_TOLERANCE`] cells on a grid and
/// [`MAX_PARKING_SUBGOAL_TOLERANCE`] px on the parking lot (each region is kept per state).
pub fn check_subgoal_tolerance(v: u32, parking: bool) -> Result<(), String> {
    let (max, unit) = if parking {
        (MAX_PARKING_SUBGOAL_TOLERANCE, "px on the parking lot")
    } else {
        (MAX_GRID_SUBGOAL_TOLERANCE, "cells on a grid")
    };
    if v <= max {
        Ok(())
    } else {
        Err(format!(
            "subgoal_tolerance = {v} is out of range: it must be from 0 to {max} {unit}"
        ))
    }
}

/// `step_thr` must be in `0..=MAX_STEP_THR`.
pub fn check_step_thr(v: u32) -> Result<(), String> {
    if v <= MAX_STEP_THR {
        Ok(())
    } else {
        Err(format!(
            "step_thr = {v} is out of range: it must be from 0 to {MAX_STEP_THR}"
        ))
    }
}

/// `iters` must be in `MIN_ITERS..=MAX_ITERS`.
pub fn check_iters(v: usize) -> Result<(), String> {
    if (MIN_ITERS..=MAX_ITERS).contains(&v) {
        Ok(())
    } else {
        Err(format!(
            "iters = {v} is out of range: it must be from {MIN_ITERS} to {MAX_ITERS}"
        ))
    }
}

/// The discount `gamma` must be finite, greater than 0 and less than 1.
pub fn check_gamma(v: f64) -> Result<(), String> {
    open_unit("gamma", v, false)
}

/// The learning rate `lr` must be finite and greater than 0.
pub fn check_lr(v: f64) -> Result<(), String> {
    positive("lr", v)
}

/// IRLFF's initial `lambda` when neither the map nor a flag sets it (`TrainConfig::default`
/// reads it; the map's `lambda_min` is checked against it then).
pub const DEFAULT_LAMBDA: f64 = 1000.0;

/// IRLFF's initial `lambda` must be finite and greater than 0.
pub fn check_lambda(v: f64) -> Result<(), String> {
    positive("lambda", v)
}

/// The annealing factor `alpha_lambda` must be greater than 0 and at most 1.
pub fn check_alpha_lambda(v: f64) -> Result<(), String> {
    open_unit("alpha_lambda", v, true)
}

/// The floor `lambda_min` must be finite, greater than 0, and at most the initial `lambda` it
/// is used with (the caller passes the lambda in effect, the default when none is given).
pub fn check_lambda_min(v: f64, lambda: f64) -> Result<(), String> {
    positive("lambda_min", v)?;
    if v <= lambda {
        Ok(())
    } else {
        Err(format!(
            "lambda_min = {} is out of range: it must be at most lambda, which is {}",
            short_float(v),
            short_float(lambda)
        ))
    }
}

/// `name` in `(0, 1)`, or `(0, 1]` when `one_allowed`; NaN and infinities are refused.
fn open_unit(name: &str, v: f64, one_allowed: bool) -> Result<(), String> {
    let ok = v > 0.0 && (v < 1.0 || (one_allowed && v == 1.0));
    if ok {
        Ok(())
    } else {
        let upper = if one_allowed {
            "at most 1"
        } else {
            "less than 1"
        };
        Err(format!(
            "{name} = {} is out of range: it must be greater than 0 and {upper}",
            short_float(v)
        ))
    }
}

/// `name` finite and greater than 0, and not subnormal (below 2.2250738585072014e-308 a
/// float has lost precision, and dividing by it overflows to infinity).
fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 && v.is_normal() {
        Ok(())
    } else {
        Err(format!(
            "{name} = {} is out of range: it must be a finite number greater than 0{}",
            short_float(v),
            if v > 0.0 && v.is_finite() {
                format!(
                    " and at least {} (not subnormal)",
                    short_float(f64::MIN_POSITIVE)
                )
            } else {
                String::new()
            }
        ))
    }
}

/// A file-name-safe slug of a map name: `[A-Za-z0-9_-]` kept (anything else becomes `_`), at
/// most 64 characters, `map` when empty; it never holds a path separator or `..`.
pub fn slug(name: &str) -> String {
    let slug: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    if slug.is_empty() {
        "map".into()
    } else {
        slug
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_costs_are_positive_finite_and_bounded() {
        for ok in [1e-3, 1.0, 4.0, MAX_COST] {
            assert_eq!(check_terrain_cost(ok), Ok(()), "{ok}");
        }
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, MAX_COST * 2.0] {
            let e = check_terrain_cost(bad).unwrap_err();
            assert!(
                e.starts_with(&format!("cost = {bad} is out of range")),
                "{e}"
            );
        }
        for ok in [0.0, 3.0, MAX_COST] {
            assert_eq!(check_cost_thr(ok), Ok(()), "{ok}");
        }
        for bad in [-0.5, f64::NAN, f64::NEG_INFINITY, MAX_COST + 1.0] {
            assert!(check_cost_thr(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn subgoal_tolerance_is_bounded_per_world_kind() {
        assert_eq!(check_subgoal_tolerance(4, false), Ok(()));
        assert!(check_subgoal_tolerance(5, false).is_err());
        assert_eq!(check_subgoal_tolerance(100, true), Ok(()));
        assert!(check_subgoal_tolerance(101, true).is_err());
    }

    #[test]
    fn gamma_is_open_unit_interval() {
        for ok in [1e-9, 0.5, 0.99, 0.999_999] {
            assert_eq!(check_gamma(ok), Ok(()), "{ok}");
        }
        for bad in [
            0.0,
            -0.1,
            1.0,
            2.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert!(check_gamma(bad).is_err(), "{bad}");
        }
        assert_eq!(
            check_gamma(1.0).unwrap_err(),
            "gamma = 1 is out of range: it must be greater than 0 and less than 1"
        );
    }

    #[test]
    fn alpha_lambda_allows_one() {
        assert_eq!(check_alpha_lambda(1.0), Ok(()));
        assert_eq!(check_alpha_lambda(0.95), Ok(()));
        for bad in [0.0, 1.000_001, -1.0, f64::NAN, f64::INFINITY] {
            assert!(check_alpha_lambda(bad).is_err(), "{bad}");
        }
        assert_eq!(
            check_alpha_lambda(2.0).unwrap_err(),
            "alpha_lambda = 2 is out of range: it must be greater than 0 and at most 1"
        );
    }

    #[test]
    fn lr_and_lambda_are_finite_positive() {
        for check in [check_lr, check_lambda] {
            assert_eq!(check(0.01), Ok(()));
            assert_eq!(check(1e6), Ok(()));
            for bad in [0.0, -0.01, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert!(check(bad).is_err(), "{bad}");
            }
        }
        assert_eq!(
            check_lr(f64::INFINITY).unwrap_err(),
            "lr = inf is out of range: it must be a finite number greater than 0"
        );
        assert_eq!(
            check_lambda(f64::NAN).unwrap_err(),
            "lambda = NaN is out of range: it must be a finite number greater than 0"
        );
    }

    #[test]
    fn lambda_min_is_positive_and_at_most_lambda() {
        assert_eq!(check_lambda_min(100.0, 1000.0), Ok(()));
        assert_eq!(check_lambda_min(1000.0, 1000.0), Ok(()));
        assert_eq!(
            check_lambda_min(1000.5, 1000.0).unwrap_err(),
            "lambda_min = 1000.5 is out of range: it must be at most lambda, which is 1000"
        );
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(check_lambda_min(bad, f64::INFINITY).is_err(), "{bad}");
        }
    }

    /// Issue 28 LOW: numbers in messages are short, a too large cost gets its own reason, a
    /// subnormal rate is refused.
    #[test]
    fn messages_print_short_numbers_and_the_right_reason() {
        let e = check_lambda_min(1e308, 1000.0).unwrap_err();
        assert_eq!(
            e,
            "lambda_min = 1e308 is out of range: it must be at most lambda, which is 1000"
        );
        let big = check_terrain_cost(2e6).unwrap_err();
        assert!(big.contains("too large to add up exactly"), "{big}");
        assert!(!big.contains("smaller"), "{big}");
        let small = check_terrain_cost(1e-4).unwrap_err();
        assert!(small.contains("a smaller cost is lost"), "{small}");
        let sub = check_lr(1e-320).unwrap_err();
        assert!(sub.starts_with("lr = 1e-320 is out of range"), "{sub}");
        assert!(sub.contains("not subnormal"), "{sub}");
        assert_eq!(check_lr(f64::MIN_POSITIVE), Ok(()));
        assert!(check_cost_thr(1e300)
            .unwrap_err()
            .starts_with("cost_thr = 1e300 "));
    }

    /// Issue 28 LOW: every invisible character the probe found is refused in a name, and
    /// ordinary letters, marks and spaces are not.
    #[test]
    fn names_refuse_every_invisible_character() {
        let found = [
            '\u{061C}',
            '\u{00AD}',
            '\u{034F}',
            '\u{115F}',
            '\u{180E}',
            '\u{2028}',
            '\u{2029}',
            '\u{3164}',
            '\u{E0001}',
            '\u{FFF9}',
            '\u{202E}',
            '\u{200B}',
            '\u{FEFF}',
            '\u{2066}',
        ];
        for c in found {
            let name = format!("ab{c}c");
            let (i, why) = hidden_format_in(&name).unwrap_or_else(|| panic!("U+{:04X}", c as u32));
            assert_eq!(i, 2);
            assert!(why.contains(&format!("U+{:04X}", c as u32)), "{why}");
        }
        for ok in ["grid12", "Müde Straße", "地图 7", "café\u{301}", "a b-c_d"] {
            assert_eq!(hidden_format_in(ok), None, "{ok}");
        }
        assert!(HIDDEN.windows(2).all(|w| w[0].1 < w[1].0));
    }

    #[test]
    fn integer_settings_have_bounds() {
        assert_eq!(check_step_thr(0), Ok(()));
        assert_eq!(check_step_thr(MAX_STEP_THR), Ok(()));
        assert_eq!(
            check_step_thr(u32::MAX).unwrap_err(),
            "step_thr = 4294967295 is out of range: it must be from 0 to 10000"
        );
        assert_eq!(check_iters(1), Ok(()));
        assert_eq!(check_iters(MAX_ITERS), Ok(()));
        assert!(check_iters(0).is_err());
        assert!(check_iters(MAX_ITERS + 1).is_err());
        assert!(check_iters(usize::MAX).is_err());
    }
}
