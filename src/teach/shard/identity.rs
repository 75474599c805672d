//! What makes two shards parts of one experiment ([`Identity`]): the maps, methods, net, seeds,
//! teacher and overrides, the unsharded command they stand for, and how two of them differ.

use super::MapRecord;
use crate::irl::net::NetKind;
use crate::teach::experiment::Overrides;
use crate::teach::imperfect::TeacherKind;
use crate::teach::protocol::Method;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What makes two shards parts of one experiment: everything that decides the run list and
/// each run's result (the parallelism and the output folder do not).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    /// The version of hiirl that ran the shard.
    pub hiirl: String,
    /// The maps, in the order given.
    pub maps: Vec<MapRecord>,
    /// The methods, in the order given.
    pub methods: Vec<Method>,
    /// The reward net.
    pub net: NetKind,
    /// Seeds `1..=seeds`.
    pub seeds: u64,
    /// The automated teacher.
    pub teacher: TeacherKind,
    /// The command line's overrides of the maps' settings.
    pub overrides: Overrides,
    /// Runs in the whole (unsharded) run list.
    pub runs: usize,
}

impl Identity {
    /// The unsharded command this experiment is, writing to `out`.
    pub fn command(&self, out: &Path) -> String {
        let list = |v: Vec<String>| v.join(",");
        let mut c = format!(
            "hiirl experiment --maps {} --methods {} --net {} --seeds {}",
            list(self.maps.iter().map(|m| m.path.clone()).collect()),
            list(self.methods.iter().map(|m| m.name().to_string()).collect()),
            self.net.name(),
            self.seeds
        );
        if !self.teacher.is_expert() {
            c.push_str(&format!(" --teacher {}", self.teacher));
        }
        for flag in self
            .overrides
            .flags()
            .into_iter()
            .chain(self.overrides.defaulted_flags())
        {
            c.push(' ');
            c.push_str(&flag);
        }
        c.push_str(&format!(" --out {}", out.display()));
        c
    }

    /// The first thing in which `self` and `other` differ, said as each has it; `None` if
    /// they are the same experiment.
    pub fn difference(&self, other: &Identity) -> Option<(String, String)> {
        let maps = |i: &Identity| {
            let paths: Vec<&str> = i.maps.iter().map(|m| m.path.as_str()).collect();
            format!("--maps {}", paths.join(","))
        };
        let methods = |i: &Identity| {
            let names: Vec<&str> = i.methods.iter().map(|m| m.name()).collect();
            format!("--methods {}", names.join(","))
        };
        let pair = |a: String, b: String| (a != b).then_some((a, b));
        pair(
            format!("hiirl {}", self.hiirl),
            format!("hiirl {}", other.hiirl),
        )
        .or_else(|| pair(maps(self), maps(other)))
        .or_else(|| pair(methods(self), methods(other)))
        .or_else(|| {
            pair(
                format!("--net {}", self.net.name()),
                format!("--net {}", other.net.name()),
            )
        })
        .or_else(|| {
            pair(
                format!("--seeds {}", self.seeds),
                format!("--seeds {}", other.seeds),
            )
        })
        .or_else(|| {
            pair(
                format!("--teacher {}", self.teacher),
                format!("--teacher {}", other.teacher),
            )
        })
        .or_else(|| {
            let flags = |o: &Overrides| {
                let f = o.flags();
                if f.is_empty() {
                    "no overrides".to_string()
                } else {
                    f.join(" ")
                }
            };
            pair(flags(&self.overrides), flags(&other.overrides))
        })
        .or_else(|| {
            pair(
                format!("{} runs", self.runs),
                format!("{} runs", other.runs),
            )
        })
    }
}
