//! Coarse qualitative route descriptions (thesis §3.1.2, A.3 §IV–V, A.4 §5): a text such as
//! "leave the room, turn right, take the second door on the left" is parsed after the
//! grammar of eq. 3.1 / A.3 Table I into controllers, routers and actions ([`grammar`]), and
//! interpreted on the global route graph by Algorithm 2's depth-first branch and bound
//! ([`interpret`]) into the most plausible target pose and its score.

pub mod benchmark;
pub mod grammar;
pub mod interpret;
pub mod quadtree;

pub use grammar::parse;
pub use interpret::{InterpretParams, Interpretation, Interpreter};

use crate::relations::NatLangDir;

/// The landmark a relation refers to (A.3's *attributed place*), as the words said it; the
/// interpreter resolves it against the floor plan's names ("the lift", "door 1.02") or
/// classes ("the door", "the room", "the corridor").
pub type Relatum = String;

/// What *until* counts (A.3: "the third junction to the left").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// A route segment branching off that does not lead through a door.
    Junction,
    /// An annotated door.
    Door,
}

/// The side a feature or landmark is on: `Some(true)` left, `Some(false)` right, `None` any.
pub type Side = Option<bool>;

/// A spatial relation with its relata (A.3 Table I's *SpatialRelation*, and A.4 §3's).
#[derive(Debug, Clone, PartialEq)]
pub enum Relation {
    /// Until the `index`-th (from 1) feature on a side (eq. 6).
    Until {
        index: usize,
        feature: Feature,
        side: Side,
    },
    /// Through a door (eq. 5).
    Through(Relatum),
    /// Out of a room or region.
    OutOf(Relatum),
    /// Along a corridor or region.
    Along(Relatum),
    /// After a landmark.
    After(Relatum),
    /// Past a landmark, on a side or either.
    Pass(Relatum, Side),
    /// Between two landmarks.
    Between(Relatum, Relatum),
    /// To a named place or room (the router of "go to the lift").
    To(Relatum),
    /// The landmark lies in this direction from where the route ends ("the kitchen is on the
    /// right", eq. 4): the landmark is the goal.
    Direction(NatLangDir, Relatum),
    /// A distance predicate: about this far, m.
    Distance(f64),
}

/// One element of a description (Alg. 2's *CRDElement*).
#[derive(Debug, Clone, PartialEq)]
pub enum Element {
    /// A landmark along the route segment (*controlmark*).
    Controller(Relation),
    /// The landmark at its end (*router*).
    Router(Relation),
    /// Turn by a natural-language direction at the end of the segment (*reorientation*).
    Turn(NatLangDir),
    /// The description ends here.
    Stop,
}

/// The elements one phrase of the text gave, with the phrase (for the messages).
#[derive(Debug, Clone, PartialEq)]
pub struct Phrase {
    pub text: String,
    pub elements: Vec<Element>,
}

/// A parsed description: its phrases in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    pub phrases: Vec<Phrase>,
}

/// Why a description gives no target.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DescriptionError {
    /// The text has no phrase in it.
    #[error("the description is empty")]
    Empty,
    /// A phrase fits no rule of the grammar.
    #[error("not understood: `{phrase}` (phrase {index})")]
    NotUnderstood { phrase: String, index: usize },
    /// A landmark's name is neither a place, room, region or door of the floor plan nor a
    /// class of them.
    #[error("`{phrase}`: no place, room or door named `{name}` on this floor plan")]
    UnknownPlace { phrase: String, name: String },
    /// A relation got a landmark of the wrong kind ("through the lift").
    #[error("`{phrase}`: `{name}` is not {wanted}")]
    WrongKind {
        phrase: String,
        name: String,
        wanted: &'static str,
    },
    /// The chair's place is not on the route graph.
    #[error("the chair at ({0:.2}, {1:.2}) is not on the route graph")]
    StartNotJoined(f64, f64),
    /// No place fits a phrase after the ones before it (every branch scored below c₁ there).
    #[error("no match: nothing fits `{phrase}`{}", after_text(.after))]
    NoMatch { phrase: String, after: String },
}

fn after_text(after: &str) -> String {
    match after.is_empty() {
        true => String::new(),
        false => format!(" after `{after}`"),
    }
}

#[cfg(test)]
mod tests;
