//! The HI-IRL protocol (Algorithm 1 of the paper) and its baselines, as a state machine.
//!
//! [`Protocol`] never blocks and never draws: [`Protocol::need`] says what it wants next (a
//! full demonstration, subgoals, a training round, a partial demonstration) and
//! [`Protocol::answer`] takes it. The automated expert, the person at the TUI, a test and a
//! saved session all drive the same code.

pub mod config;
pub mod driver;
pub mod effort;
pub mod eval;
pub mod experiment;
pub mod imperfect;
pub mod protocol;
pub mod recorded;
pub mod round;
pub mod settings;
pub mod shard;
pub mod stars;
pub mod suggest;
pub mod teacher;
pub mod verdict;
pub mod volunteer;

pub use eval::{evaluate, Evaluation};
pub use imperfect::{SimulatedTeacher, TeacherKind};
pub use protocol::{
    Answer, Ask, Attempt, AttemptStarts, CheckError, CurvePoint, DemoRecord, Giver, Method, Need,
    Protocol, ProtocolConfig, ProtocolVariant, Request, SubgoalSource, AMBIGUITY_REQUESTS,
};
pub use recorded::Recorded;
pub use suggest::{suggest_subgoals, SuggestRule};
pub use teacher::{AutoExpert, Teacher};
pub use verdict::Verdict;
