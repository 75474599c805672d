//! The toolkit both terminal screens (`teach` and `edit`) are built from, so a fix to one is a
//! fix to both: key tables with one modifier rule and the help they generate ([`keys`]), the
//! screen's fixed rows and text wrapping ([`layout`], pure maths a model may use), the status
//! bar with its wrapping message and its key bar ([`status`]), the dialogs (`dialog`), the
//! colour roles with a `NO_COLOR` fallback ([`theme`]), the terrain classes' colours and costs
//! ([`terrain`]), the parking lot's pixel canvas (`pixels`) and the one mapping between
//! terminal cells and a world's cells or pixels both screens use ([`viewport`]).

pub(crate) mod dialog;
pub mod keys;
pub mod layout;
pub(crate) mod pixels;
pub mod status;
pub mod terrain;
pub mod theme;
pub mod viewport;
