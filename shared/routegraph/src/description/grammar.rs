//! The text grammar of coarse route descriptions, after eq. 3.1 and A.3 Table I:
//!
//! ```text
//! description   ::= phrase { ("," | ";" | "." | "then" | "and") phrase }
//! phrase        ::= { filler } clause { clause }
//! clause        ::= "stop" [ "at" relatum ]
//!                 | ("turn" | "bear" | "take a" | "make a") direction [ "at" ordinal feature ]
//!                 | "take" ordinal feature side          → until, turn, (door: through)
//!                 | ("leave" | "exit" | "out of") relatum                  → router out of
//!                 | ("until" | "till" | "as far as" | "reach") ordinal feature [side] → until
//!                 | ("until" | "to" | "towards" | "enter") relatum          → router to
//!                 | "through" relatum                                       → router through
//!                 | "through" ordinal "door" side                           → as "take"
//!                 | ("along" | "follow" | "down" | "up") relatum            → controller along
//!                 | ("past" | "pass" ["by"]) relatum [side]                 → controller pass
//!                 | "after" relatum                                         → controller after
//!                 | "between" relatum "and" relatum                         → router between
//!                 | "for" ["about"] number unit                             → distance predicate
//!                 | relatum ("is" | "are") [ "on" ] direction               → router direction
//!                 | "on" side ("is" | "you see") relatum                    → router direction
//! direction     ::= "left" | "right" | "around" | "back" | "front left" | … | N "o'clock"
//!                 | N "degrees" [ "to the" ] ("left" | "right")
//! feature       ::= "junction" | "crossing" | "corridor" | "turning" | "left" | "right" | "door"
//! ```
//!
//! Fillers ("please", "you", "go", "drive", "straight ahead", …) carry no meaning of their
//! own. A phrase that fits no rule is refused with its words and its place in the text.

use super::{Description, DescriptionError, Element, Feature, Phrase, Relation, Side};
use crate::relations::{Granularity, NatLangDir};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Words that start a new clause inside a phrase.
const CLAUSE_WORDS: &[&str] = &[
    "until", "till", "through", "along", "past", "after", "between", "to", "for",
];
/// Words that mean nothing at the start of a clause.
const FILLERS: &[&str] = &[
    "please", "now", "then", "and", "so", "first", "firstly", "finally", "also", "just", "you",
    "we", "i", "will", "should", "must", "can", "have", "need", "want", "simply", "there",
];
/// Verbs of moving on, and what may follow them, with no relation of their own.
const MOTION: &[&str] = &[
    "go", "drive", "continue", "keep", "carry", "head", "move", "walk", "roll", "ride", "proceed",
    "going", "driving", "straight", "ahead", "forward", "forwards", "on",
];

/// Parses a route description into its phrases' elements.
pub fn parse(text: &str) -> Result<Description, DescriptionError> {
    let mut phrases = Vec::new();
    for (k, phrase) in split_phrases(text).into_iter().enumerate() {
        let words = words_of(&phrase);
        let mut elements = Vec::new();
        for clause in split_clauses(&words) {
            let parsed = parse_clause(&clause).ok_or_else(|| DescriptionError::NotUnderstood {
                phrase: phrase.clone(),
                index: k + 1,
            })?;
            elements.extend(parsed);
        }
        phrases.push(Phrase {
            text: phrase,
            elements,
        });
    }
    match phrases.is_empty() {
        true => Err(DescriptionError::Empty),
        false => Ok(Description { phrases }),
    }
}

/// The text cut at punctuation (not a point between digits, as in "1.02"), "then" and "and"
/// (not the "and" of "between … and …").
fn split_phrases(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.to_lowercase().replace('’', "'").chars().collect();
    let mut pieces = vec![String::new()];
    for (i, &c) in chars.iter().enumerate() {
        let digit = |j: Option<usize>| {
            j.and_then(|j| chars.get(j))
                .is_some_and(char::is_ascii_digit)
        };
        let point_in_number = c == '.' && digit(i.checked_sub(1)) && digit(Some(i + 1));
        match c {
            ',' | ';' | '!' | '?' | '\n' | ':' => pieces.push(String::new()),
            '.' if !point_in_number => pieces.push(String::new()),
            _ => pieces.last_mut().into_iter().for_each(|p| p.push(c)),
        }
    }
    let mut out = Vec::new();
    for piece in pieces {
        let mut current: Vec<&str> = Vec::new();
        let mut between = false;
        for w in piece.split_whitespace() {
            let and_splits = w == "and" && !std::mem::take(&mut between);
            if w == "then" || and_splits {
                out.push(current.join(" "));
                current.clear();
                continue;
            }
            between |= w == "between";
            current.push(w);
        }
        out.push(current.join(" "));
    }
    out.retain(|p| !p.trim().is_empty());
    out
}

/// A phrase's words, stripped of quotes and brackets.
fn words_of(phrase: &str) -> Vec<String> {
    phrase
        .split_whitespace()
        .map(|w| w.trim_matches(|c: char| !(c.is_alphanumeric() || c == '.' || c == '\'')))
        .map(|w| w.trim_end_matches('.').to_string())
        .filter(|w| !w.is_empty())
        .collect()
}

/// The phrase cut before each clause word (not a "to" that begins a direction: "turn to the
/// left").
fn split_clauses(words: &[String]) -> Vec<Vec<&str>> {
    let mut clauses: Vec<Vec<&str>> = vec![Vec::new()];
    for (i, w) in words.iter().enumerate() {
        let rest: Vec<&str> = words[i + 1..].iter().map(String::as_str).collect();
        let starts = i > 0
            && CLAUSE_WORDS.contains(&w.as_str())
            && !(w == "to" && direction(&rest).is_some_and(|(_, n)| n == rest.len()))
            && !(w == "to" && matches!(words[i - 1].as_str(), "up" | "get" | "come" | "next"))
            && !(w == "for" && number(&rest).is_none());
        if starts && !clauses.last().is_some_and(Vec::is_empty) {
            clauses.push(Vec::new());
        }
        clauses.last_mut().into_iter().for_each(|c| c.push(w));
    }
    clauses
}

/// The clause's elements; `None` if it fits no rule.
fn parse_clause(words: &[&str]) -> Option<Vec<Element>> {
    let w = strip_fillers(words);
    use Element::{Controller, Router};
    let first = *w.first().unwrap_or(&"");
    let rest = w.get(1..).unwrap_or(&[]);
    Some(match first {
        "" => Vec::new(),
        "stop" => stop(rest)?,
        "turn" | "bear" | "veer" => turn(rest.strip_prefix(&["to"]).unwrap_or(rest))?,
        "take" | "make" if rest.first() == Some(&"a") => turn(&rest[1..])?,
        "take" => take(rest)?,
        "leave" | "exit" if side_suffix(rest).is_none() => {
            vec![Router(Relation::OutOf(relatum(rest)?))]
        }
        "leave" => vec![pass(rest)?],
        "get" | "out" => {
            let r = rest
                .strip_prefix(&["out", "of"])
                .or(rest.strip_prefix(&["of"]))?;
            vec![Router(Relation::OutOf(relatum(r)?))]
        }
        "until" | "till" | "reach" | "as" | "up" if !is_along(first, rest) => until(first, rest)?,
        "to" | "towards" | "toward" | "into" | "enter" => to(first, rest)?,
        "through" if indexed_feature(rest).is_some() => take(rest)?,
        "through" => vec![Router(Relation::Through(relatum(rest)?))],
        "along" | "follow" | "down" | "up" => vec![Controller(Relation::Along(relatum(rest)?))],
        "past" | "pass" => vec![pass(rest.strip_prefix(&["by"]).unwrap_or(rest))?],
        "after" => vec![Controller(Relation::After(relatum(rest)?))],
        "between" => between(rest)?,
        "for" => vec![Controller(Relation::Distance(number(rest)?.0))],
        "on" | "at" => on_side_is(w)?,
        _ => match number(w) {
            Some((m, n)) if n == w.len() => vec![Controller(Relation::Distance(m))],
            _ => statement(w)?,
        },
    })
}

fn strip_fillers<'a>(words: &'a [&'a str]) -> &'a [&'a str] {
    let mut w = words;
    while let Some((first, rest)) = w.split_first() {
        let to_verb = *first == "to"
            && rest
                .first()
                .is_some_and(|v| MOTION.contains(v) || is_verb(v));
        let on_side = *first == "on" && matches!(rest.first(), Some(&"the") | Some(&"your"));
        match FILLERS.contains(first) || to_verb || (MOTION.contains(first) && !on_side) {
            true => w = rest,
            false => break,
        }
    }
    w
}

fn is_verb(w: &str) -> bool {
    matches!(
        w,
        "turn" | "take" | "leave" | "exit" | "pass" | "follow" | "stop" | "enter"
    )
}

/// "up to the second junction" and "as far as the lift" are *until*; "up the corridor" is
/// *along*.
fn is_along(first: &str, rest: &[&str]) -> bool {
    first == "up" && rest.first() != Some(&"to")
}

fn stop(rest: &[&str]) -> Option<Vec<Element>> {
    match rest {
        [] | ["there"] | ["here"] => Some(vec![Element::Stop]),
        ["at" | "by" | "in" | "near", r @ ..] => Some(vec![
            Element::Router(Relation::To(relatum(r)?)),
            Element::Stop,
        ]),
        _ => None,
    }
}

/// "turn left", "turn around", "turn 90 degrees to the right", "turn left at the second
/// junction" (until that junction, then the turn).
fn turn(rest: &[&str]) -> Option<Vec<Element>> {
    let (dir, n) = direction(rest)?;
    let tail = &rest[n..];
    let into_corridor =
        matches!(tail, ["into" | "onto", ..]) && tail.len() <= 3 && is_corridor(tail);
    match tail {
        [] => Some(vec![Element::Turn(dir)]),
        _ if into_corridor => Some(vec![Element::Turn(dir)]),
        ["at" | "by", t @ ..] => {
            let (index, feature, n) = indexed_feature(t)?;
            let side = side_of(dir);
            (n == t.len()).then_some(())?;
            let until = Relation::Until {
                index,
                feature,
                side,
            };
            Some(vec![Element::Router(until), Element::Turn(dir)])
        }
        _ => None,
    }
}

fn is_corridor(words: &[&str]) -> bool {
    words
        .last()
        .is_some_and(|w| matches!(*w, "corridor" | "hallway" | "hall" | "passage"))
}

/// "take the second door on the left": until it, turn to it, and through it if a door.
fn take(rest: &[&str]) -> Option<Vec<Element>> {
    let (index, feature, n) = indexed_feature(rest)?;
    let (side, m) = match side_words(&rest[n..]) {
        Some(s) => s,
        // "the second left": the side is the feature's word.
        None => (named_side(rest.get(n.checked_sub(1)?)?)?, 0),
    };
    (n + m == rest.len()).then_some(())?;
    let side = side?;
    let dir = NatLangDir::side(side).at(Granularity::Clock4);
    let mut out = vec![
        Element::Router(Relation::Until {
            index,
            feature,
            side: Some(side),
        }),
        Element::Turn(dir),
    ];
    if feature == Feature::Door {
        out.push(Element::Router(Relation::Through("door".into())));
    }
    Some(out)
}

fn until(first: &str, rest: &[&str]) -> Option<Vec<Element>> {
    let r = match first {
        "as" => rest.strip_prefix(&["far", "as"])?,
        "up" => rest.strip_prefix(&["to"])?,
        _ => rest,
    };
    let r = r
        .strip_prefix(&["you", "reach"])
        .or(r.strip_prefix(&["you", "get", "to"]))
        .or(r.strip_prefix(&["you", "come", "to"]))
        .unwrap_or(r);
    if let Some((index, feature, n)) = indexed_feature(r) {
        let (side, m) = match side_words(&r[n..]) {
            Some(s) => s,
            None => (named_side(r[n - 1]).flatten(), 0),
        };
        (n + m == r.len()).then_some(())?;
        let until = Relation::Until {
            index,
            feature,
            side,
        };
        return Some(vec![Element::Router(until)]);
    }
    Some(vec![Element::Router(Relation::To(relatum(r)?))])
}

fn to(first: &str, rest: &[&str]) -> Option<Vec<Element>> {
    let r = relatum(rest)?;
    match (first, r == "room") {
        // "enter the room": through the door ahead.
        ("enter" | "into", true) => Some(vec![Element::Router(Relation::Through("door".into()))]),
        _ => Some(vec![Element::Router(Relation::To(r))]),
    }
}

/// "past the lift", "pass the lift on your left", "leave the lift on the right".
fn pass(rest: &[&str]) -> Option<Element> {
    let (side, n) = side_suffix(rest).unwrap_or((None, 0));
    let r = relatum(&rest[..rest.len() - n])?;
    Some(Element::Controller(Relation::Pass(r, side)))
}

fn between(rest: &[&str]) -> Option<Vec<Element>> {
    let k = rest.iter().position(|w| *w == "and")?;
    let (a, b) = (relatum(&rest[..k])?, relatum(&rest[k + 1..])?);
    Some(vec![Element::Router(Relation::Between(a, b))])
}

/// "on the left is the kitchen", "on your right you see the lift".
fn on_side_is(w: &[&str]) -> Option<Vec<Element>> {
    let (dir, n) = direction(&w[1..])?;
    let rest = &w[1 + n..];
    let rest = rest
        .strip_prefix(&["is"])
        .or(rest.strip_prefix(&["are"]))
        .or(rest.strip_prefix(&["you", "see"]))
        .or(rest.strip_prefix(&["you", "will", "see"]))
        .or(rest.strip_prefix(&["there", "is"]))
        .unwrap_or(rest);
    Some(vec![Element::Router(Relation::Direction(
        dir,
        relatum(rest)?,
    ))])
}

/// "the kitchen is on the right", "the lift is ahead", "the kitchen on your left".
fn statement(w: &[&str]) -> Option<Vec<Element>> {
    let verb = w.iter().position(|x| matches!(*x, "is" | "are" | "lies"));
    let (name, tail) = match verb {
        Some(k) => (&w[..k], &w[k + 1..]),
        None => {
            let (_, n) = side_suffix(w)?;
            (&w[..w.len() - n], &w[w.len() - n..])
        }
    };
    let tail = tail.strip_prefix(&["then"]).unwrap_or(tail);
    let tail = tail
        .strip_prefix(&["on"])
        .or(tail.strip_prefix(&["to"]))
        .or(tail.strip_prefix(&["at"]))
        .unwrap_or(tail);
    let (dir, n) = direction(tail)?;
    (n == tail.len()).then_some(())?;
    Some(vec![Element::Router(Relation::Direction(
        dir,
        relatum(name)?,
    ))])
}

/// The landmark's words without articles; `None` if nothing is left. "my" and "your" stay:
/// a place named on the spot may be "my window" (the lookup tries the name without them).
fn relatum(words: &[&str]) -> Option<String> {
    let w: Vec<&str> = words
        .iter()
        .copied()
        .skip_while(|w| matches!(*w, "the" | "a" | "an" | "this" | "that"))
        .collect();
    let ok = !w.is_empty() && w.iter().all(|x| !CLAUSE_WORDS.contains(x) || *x == "to");
    ok.then(|| w.join(" "))
}

/// "the second junction", "the next door", "the first left": (index, feature, words used).
fn indexed_feature(words: &[&str]) -> Option<(usize, Feature, usize)> {
    let w = words.strip_prefix(&["the"]).unwrap_or(words);
    let skip = words.len() - w.len();
    let index = ordinal(w.first()?)?;
    let feature = match *w.get(1)? {
        "junction" | "crossing" | "intersection" | "turning" | "turn" | "corridor" | "branch"
        | "opening" | "left" | "right" => Feature::Junction,
        "door" | "doorway" => Feature::Door,
        _ => return None,
    };
    Some((index, feature, skip + 2))
}

fn ordinal(w: &str) -> Option<usize> {
    Some(match w {
        "first" | "1st" | "next" | "one" => 1,
        "second" | "2nd" | "two" => 2,
        "third" | "3rd" | "three" => 3,
        "fourth" | "4th" | "four" => 4,
        "fifth" | "5th" | "five" => 5,
        "sixth" | "6th" | "six" => 6,
        _ => return None,
    })
}

fn named_side(w: &str) -> Option<Side> {
    match w {
        "left" => Some(Some(true)),
        "right" => Some(Some(false)),
        _ => Some(None),
    }
}

/// "on the left", "to your right", "on the left-hand side": the side and the words used.
fn side_words(w: &[&str]) -> Option<(Side, usize)> {
    let (prep, rest) = w.split_first()?;
    matches!(*prep, "on" | "to").then_some(())?;
    let r = rest
        .strip_prefix(&["the"])
        .or(rest.strip_prefix(&["your"]))
        .unwrap_or(rest);
    let used = w.len() - r.len();
    let side = match *r.first()? {
        "left" | "left-hand" => true,
        "right" | "right-hand" => false,
        _ => return None,
    };
    let side_word = usize::from(r.get(1) == Some(&"side"));
    Some((Some(side), used + 1 + side_word))
}

/// A side phrase ending the words: the side and how many words it took.
fn side_suffix(w: &[&str]) -> Option<(Side, usize)> {
    (1..=w.len().min(4)).rev().find_map(|n| {
        let tail = &w[w.len() - n..];
        side_words(tail).filter(|&(_, used)| used == n)
    })
}

fn side_of(dir: NatLangDir) -> Side {
    match dir.beta {
        b if b > 0.1 && b < PI - 0.1 => Some(true),
        b if b < -0.1 && b > -PI + 0.1 => Some(false),
        _ => None,
    }
}

/// A natural-language direction at the start of `w` and the words it took.
fn direction(w: &[&str]) -> Option<(NatLangDir, usize)> {
    let lead = w
        .iter()
        .take_while(|x| matches!(**x, "the" | "your" | "to" | "on" | "in" | "straight"))
        .count();
    let r = &w[lead..];
    let d = |beta: f64, g: Granularity, n: usize| Some((NatLangDir::new(beta, g), lead + n));
    match r {
        ["front" | "half" | "slightly", "left", ..] => d(FRAC_PI_4, Granularity::Clock8, 2),
        ["front" | "half" | "slightly", "right", ..] => d(-FRAC_PI_4, Granularity::Clock8, 2),
        ["back" | "sharp", "left", ..] => d(3.0 * FRAC_PI_4, Granularity::Clock8, 2),
        ["back" | "sharp", "right", ..] => d(-3.0 * FRAC_PI_4, Granularity::Clock8, 2),
        ["left" | "left-hand", ..] => d(FRAC_PI_2, Granularity::Clock4, 1),
        ["right" | "right-hand", ..] => d(-FRAC_PI_2, Granularity::Clock4, 1),
        ["around" | "round" | "back" | "about" | "behind", ..] => d(PI, Granularity::Clock4, 1),
        ["front", "of", "you", ..] => d(0.0, Granularity::Clock4, 3),
        ["ahead" | "front" | "forward", ..] => d(0.0, Granularity::Clock4, 1),
        [h, "o'clock", ..] => {
            let dir = NatLangDir::clock(h.parse().ok()?)?;
            Some((dir, lead + 2))
        }
        [deg, "degrees" | "degree", rest @ ..] => degrees(deg.parse().ok()?, rest, lead),
        _ => None,
    }
}

/// "90 degrees to the left", "180 degrees": the nearest 8-clock direction.
fn degrees(deg: f64, rest: &[&str], lead: usize) -> Option<(NatLangDir, usize)> {
    let side = direction(rest).filter(|(s, _)| s.beta.abs() > 0.1 && s.beta.abs() < PI - 0.1);
    let (sign, n) = match side {
        Some((s, n)) => (s.beta.signum(), n),
        None if (deg - 180.0).abs() < 1.0 => (1.0, 0),
        None => return None,
    };
    let beta = (sign * deg.to_radians() / FRAC_PI_4).round() * FRAC_PI_4;
    let g = match (beta / FRAC_PI_2).fract().abs() < 1e-9 {
        true => Granularity::Clock4,
        false => Granularity::Clock8,
    };
    Some((NatLangDir::new(beta, g), lead + 2 + n))
}

/// "about 10 metres", "5 m": metres and the words used.
fn number(w: &[&str]) -> Option<(f64, usize)> {
    let lead = w
        .iter()
        .take_while(|x| {
            matches!(
                **x,
                "about" | "around" | "roughly" | "some" | "approximately"
            )
        })
        .count();
    let r = &w[lead..];
    let value: f64 = match *r.first()? {
        "one" => 1.0,
        "two" => 2.0,
        "three" => 3.0,
        "five" => 5.0,
        "ten" => 10.0,
        "twenty" => 20.0,
        n => n.trim_end_matches('m').parse().ok()?,
    };
    let unit = r
        .get(1)
        .is_some_and(|u| matches!(*u, "m" | "metre" | "metres" | "meter" | "meters"));
    (value.is_finite() && value > 0.0).then_some((value, lead + 1 + usize::from(unit)))
}
