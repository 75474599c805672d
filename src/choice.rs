//! Named choices without clap: the closed enums (`--net`, `--method`, `--ask`, ...) that a
//! command line, a results file or a save names by a word, read and written by that word.
//!
//! With the `cli` feature the same enums also derive clap's `ValueEnum` (for `--help`'s lists);
//! a test in `teach::experiment` holds the two lists of names to each other.

/// A closed set of choices, each with the name a person types.
pub trait Choice: Copy + PartialEq + Sized + 'static {
    /// Every choice, in the order `--help` lists them.
    const ALL: &'static [Self];

    /// The name a person types (`map-fcn`, `hiirl`, `ambiguous`).
    fn choice_name(self) -> &'static str;

    /// The choice named exactly `name`, if any.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.choice_name() == name)
    }

    /// Every name, in order, for an error message (`state-cnn, map-fcn, ...`).
    fn names() -> String {
        Self::ALL
            .iter()
            .map(|c| c.choice_name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Implement [`Choice`] for an enum from its variants and their names, in order.
macro_rules! choices {
    ($t:ty { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $crate::choice::Choice for $t {
            const ALL: &'static [Self] = &[$(<$t>::$variant),+];

            fn choice_name(self) -> &'static str {
                match self {
                    $(<$t>::$variant => $name),+
                }
            }
        }
    };
}
pub(crate) use choices;

#[cfg(test)]
mod tests {
    use super::Choice;

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Two {
        One,
        Other,
    }
    choices!(Two { One => "one", Other => "the-other" });

    #[test]
    fn a_choice_reads_back_its_own_name_and_nothing_else() {
        for &c in Two::ALL {
            assert_eq!(Two::from_name(c.choice_name()), Some(c));
        }
        assert_eq!(Two::from_name("One"), None);
        assert_eq!(Two::from_name("the-other "), None);
        assert_eq!(Two::names(), "one, the-other");
    }
}
