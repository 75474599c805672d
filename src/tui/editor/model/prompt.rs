//! The editor's one-line prompts: what each asks, the text typed, and what an answer does to
//! the map (a name, a terrain class, a cost, a size, the description), refused as the loader
//! would refuse it.

use super::{sentence, Editor, Mode, MIN_SIDE};
use crate::tui::editor::doc::{MapDoc, PlaceList, FREE};
use crate::tui::editor::keys::action_for;
use crate::world::limits;
use crate::world::map_file::{parse_world, Place, TerrainSpec};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// What a one-line prompt asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ask {
    /// The map's name.
    Name,
    /// A new terrain class: `CHAR COST [NAME]`.
    AddClass,
    /// A new cost for terrain class `k`.
    Cost(usize),
    /// The grid's new size: `COLSxROWS`.
    Size,
    /// A new name for terrain class `k`.
    Rename(usize),
    /// The map's one-sentence description.
    Description,
}

/// A one-line prompt: what it asks, the text so far, and why the last Enter was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prompt {
    /// What it asks for.
    pub ask: Ask,
    /// The text typed so far.
    pub text: String,
    /// The refusal of the last Enter (the text stays, to be fixed).
    pub error: Option<String>,
    /// Whether `text` is the old value, selected: the first character typed replaces it
    /// (Backspace clears it), while Right or End keeps it for editing.
    pub selected: bool,
}

/// The most characters a prompt takes (a class name is at most 64 of them).
const PROMPT_MAX: usize = 100;

/// The class `CHAR COST [NAME]` typed at the prompt (the name defaults to "terrain CHAR");
/// [`check_classes`] then judges it as the loader would.
pub(crate) fn parse_class(text: &str) -> Result<TerrainSpec, String> {
    const HOW: &str = "type CHAR COST [NAME], e.g. `~ 20 river`";
    let text = text.trim();
    let (ch, rest) = text.split_once(char::is_whitespace).unwrap_or((text, ""));
    let mut chars = ch.chars();
    let (Some(c), None) = (chars.next(), chars.next()) else {
        return Err(if ch.is_empty() {
            format!("Nothing typed: {HOW}.")
        } else {
            format!("`{ch}` is not one character: {HOW}.")
        });
    };
    let rest = rest.trim_start();
    let (cost, name) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
    if cost.is_empty() {
        return Err(format!("No cost: {HOW}."));
    }
    let cost = parse_cost(cost)?;
    let name = match name.trim() {
        "" => default_class_name(c),
        n => n.to_string(),
    };
    Ok(TerrainSpec {
        char: c,
        name,
        cost: Some(cost),
    })
}

/// The name a class gets when none is typed: "terrain ~".
pub(crate) fn default_class_name(c: char) -> String {
    format!("terrain {c}")
}

/// "`~` (name river, cost 20)": how messages name a terrain class.
pub(crate) fn class_text(t: &TerrainSpec) -> String {
    format!(
        "`{}` (name {}, cost {})",
        t.char,
        t.name,
        t.cost.unwrap_or(1.0)
    )
}

/// `text` (a loader's sentence) with each "terrain class N" of `terrain` named as the editor
/// names a class, "terrain class `m` (mud)": the editor shows no list positions (its brush keys
/// count from 3). A name the sentence gives after the number (`("mud")`) is not said twice.
pub(crate) fn name_classes(text: &str, terrain: &[TerrainSpec]) -> String {
    const HEAD: &str = "terrain class ";
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(HEAD) {
        out.push_str(&rest[..at + HEAD.len()]);
        rest = &rest[at + HEAD.len()..];
        let digits = rest.len() - rest.trim_start_matches(|c: char| c.is_ascii_digit()).len();
        let Some(t) = (rest[..digits].parse::<usize>().ok()).and_then(|k| terrain.get(k)) else {
            continue;
        };
        rest = &rest[digits..];
        rest = rest
            .strip_prefix(&format!(" ({:?})", t.name))
            .unwrap_or(rest);
        out.push_str(&format!("`{}` ({})", t.char, t.name));
    }
    out.push_str(rest);
    out
}

/// `text` with each place written as the map file writes it, `Cell(0, 2)` or `Pose(x: 30, y:
/// 30, heading: 0)`, written as teach writes it, `(0, 2)` or `(x 30, y 30, h 0)`.
pub(crate) fn place_words(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(['C', 'P']) {
        out.push_str(&rest[..at]);
        rest = &rest[at..];
        let inner = ["Cell(", "Pose("]
            .iter()
            .find_map(|head| rest.strip_prefix(head))
            .and_then(|r| Some((r, r.find(')')?)));
        let place = inner.and_then(|(r, end)| {
            let parts: Vec<&str> = r[..end].split(", ").collect();
            let num = |s: &str, key: &str| s.strip_prefix(key)?.parse::<i64>().ok();
            let label = match parts.as_slice() {
                [a, b] if rest.starts_with('C') => format!("({}, {})", num(a, "")?, num(b, "")?),
                [x, y, h] if rest.starts_with('P') => format!(
                    "(x {}, y {}, h {})",
                    num(x, "x: ")?,
                    num(y, "y: ")?,
                    num(h, "heading: ")?
                ),
                _ => return None,
            };
            Some((label, "Cell(".len() + end + 1))
        });
        match place {
            Some((label, used)) => {
                out.push_str(&label);
                rest = &rest[used..];
            }
            None => {
                out.push(rest.chars().next().unwrap_or(' '));
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Judge the description `text` with the real loader, on a small map that is otherwise sound:
/// `Err` is the loader's sentence about it.
pub(crate) fn check_description(text: &str) -> Result<(), String> {
    let mut probe = MapDoc::new_grid("probe", 3, 1);
    probe.toggle(PlaceList::TestStarts, Place::Cell(0, 1));
    probe.description = text.to_string();
    parse_world(&probe.to_ron(), "description")
        .map(|_| ())
        .map_err(|e| sentence(&e, &[]))
}

/// A cost as typed: a number (the loader then says whether it is in range).
fn parse_cost(text: &str) -> Result<f64, String> {
    text.parse::<f64>().map_err(|_| {
        format!(
            "`{text}` is not a number: a cost is a number from {} to {}, e.g. 20.",
            limits::MIN_COST,
            limits::MAX_COST
        )
    })
}

/// Judge the terrain classes `terrain` with the real loader, on a small map that is otherwise
/// sound: `Err` is the loader's sentence about them.
pub(crate) fn check_classes(terrain: &[TerrainSpec]) -> Result<(), String> {
    let mut probe = MapDoc::new_grid("probe", 3, 1);
    probe.toggle(PlaceList::TestStarts, Place::Cell(0, 1));
    if let Some(list) = probe.terrain_mut() {
        *list = terrain.to_vec();
    }
    parse_world(&probe.to_ron(), "terrain")
        .map(|_| ())
        .map_err(|e| sentence(&e, terrain))
}

/// A size `COLSxROWS` as typed, each side from `MIN_SIDE` to the grid limit (as `--size`).
pub fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let (lo, hi) = (MIN_SIDE, limits::MAX_GRID_SIDE);
    let text = text.trim();
    let bad = || format!("`{text}` is not a size; type COLSxROWS, e.g. 16x16 ({lo} to {hi} each).");
    let (c, r) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let c: usize = c.trim().parse().map_err(|_| bad())?;
    let r: usize = r.trim().parse().map_err(|_| bad())?;
    if ![c, r].iter().all(|v| (lo..=hi).contains(v)) {
        return Err(format!(
            "Size {c}x{r} is out of range: each side must be from {lo} to {hi}."
        ));
    }
    Ok((c, r))
}

impl Editor {
    /// Open the one-line prompt `ask` with `text` already typed.
    pub(super) fn open_prompt(&mut self, ask: Ask, text: String) {
        self.mode = Mode::Prompt(Prompt {
            ask,
            selected: !text.is_empty(),
            text,
            error: None,
        });
    }

    pub(super) fn prompt_key(&mut self, k: KeyEvent, mut p: Prompt) {
        match k.code {
            KeyCode::Enter => {
                if let Err(why) = self.answer(p.ask, &p.text) {
                    p.error = Some(why);
                    self.mode = Mode::Prompt(p);
                }
            }
            KeyCode::Esc => {
                self.message = match p.ask {
                    Ask::Name => "Name unchanged.",
                    Ask::AddClass => "No class added.",
                    Ask::Cost(_) => "Cost unchanged.",
                    Ask::Size => "Size unchanged.",
                    Ask::Rename(_) => "Class name unchanged.",
                    Ask::Description => "Description unchanged.",
                }
                .into();
            }
            KeyCode::Right | KeyCode::End | KeyCode::Left | KeyCode::Home => {
                // Keep the old value to edit it (the cursor stays at its end).
                p.selected = false;
                self.mode = Mode::Prompt(p);
            }
            KeyCode::Backspace => {
                if std::mem::take(&mut p.selected) {
                    p.text.clear();
                } else {
                    p.text.pop();
                }
                self.mode = Mode::Prompt(p);
            }
            KeyCode::Char(c) if !c.is_control() && !k.modifiers.contains(KeyModifiers::CONTROL) => {
                // The old value, still selected, gives way to what is typed.
                if std::mem::take(&mut p.selected) {
                    p.text.clear();
                }
                // A name has room to be typed past its limit, so the loader's refusal says so.
                let most = match p.ask {
                    Ask::Name | Ask::Rename(_) => limits::MAX_NAME_CHARS + 1,
                    Ask::Description => limits::MAX_DESCRIPTION_CHARS + 1,
                    _ => PROMPT_MAX,
                };
                if p.text.chars().count() < most {
                    p.text.push(c);
                }
                self.mode = Mode::Prompt(p);
            }
            _ => self.mode = Mode::Prompt(p),
        }
    }

    /// Carry out the prompt's answer `text`, or say why not (the map unchanged).
    pub(super) fn answer(&mut self, ask: Ask, text: &str) -> Result<(), String> {
        match ask {
            Ask::Name => {
                // Refused here, where it is typed, as the loader would refuse it at load.
                if let Some((_, why)) = limits::hidden_format_in(text) {
                    return Err(format!("The name {why}."));
                }
                if text != self.doc.name {
                    self.doc.name = text.to_string();
                    self.changed();
                }
                self.message = format!("Name: {:?}.", self.doc.name);
            }
            Ask::AddClass => self.add_class(text)?,
            Ask::Cost(_) if text.trim().is_empty() => self.message = "Cost unchanged.".into(),
            Ask::Cost(k) => self.set_cost(k, text)?,
            Ask::Rename(k) => self.rename_class(k, text)?,
            Ask::Description => {
                check_description(text)?;
                if text != self.doc.description {
                    self.doc.description = text.to_string();
                    self.changed();
                }
                self.message = format!("Description: {:?}.", self.doc.description);
            }
            Ask::Size => self.resize_to(text)?,
        }
        Ok(())
    }

    /// Add the class `CHAR COST [NAME]` typed, as the brush.
    fn add_class(&mut self, text: &str) -> Result<(), String> {
        let spec = parse_class(text)?;
        let mut terrain = self.doc.terrain().to_vec();
        terrain.push(spec.clone());
        check_classes(&terrain)?;
        let k = terrain.len() - 1;
        if let Some(list) = self.doc.terrain_mut() {
            *list = terrain;
        }
        self.brush = u8::try_from(k + 2).unwrap_or(1);
        self.changed();
        let own = KeyEvent::from(KeyCode::Char(spec.char));
        let pick = if k < 7 {
            format!("key {}", k + 3)
        } else if action_for(&own).is_none() {
            format!("key {}", spec.char)
        } else {
            format!("{} is another key's; Tab reaches it", spec.char)
        };
        self.message = format!(
            "Added terrain class {}; it is the brush ({pick}).",
            class_text(&spec)
        );
        Ok(())
    }

    /// Set class `k`'s cost to the one typed.
    fn set_cost(&mut self, k: usize, text: &str) -> Result<(), String> {
        let cost = parse_cost(text.trim())?;
        let mut terrain = self.doc.terrain().to_vec();
        let t = terrain
            .get_mut(k)
            .ok_or_else(|| "That terrain class is gone.".to_string())?;
        t.cost = Some(cost);
        let label = format!("`{}` ({})", t.char, t.name);
        check_classes(&terrain)?;
        if self.doc.terrain() != terrain.as_slice() {
            if let Some(list) = self.doc.terrain_mut() {
                *list = terrain;
            }
            self.changed();
        }
        self.message = format!("The cost of {label} is {cost}.");
        Ok(())
    }

    /// Name class `k` as typed.
    fn rename_class(&mut self, k: usize, text: &str) -> Result<(), String> {
        let mut terrain = self.doc.terrain().to_vec();
        let t = terrain
            .get_mut(k)
            .ok_or_else(|| "That terrain class is gone.".to_string())?;
        let name = text.trim();
        if name.is_empty() {
            return Err(format!(
                "A class needs a name: type one, e.g. `river` (Esc keeps {:?}).",
                t.name
            ));
        }
        t.name = name.to_string();
        let ch = t.char;
        check_classes(&terrain)?;
        if self.doc.terrain() != terrain.as_slice() {
            if let Some(list) = self.doc.terrain_mut() {
                *list = terrain;
            }
            self.changed();
        }
        self.message = format!("Class `{ch}` is named {name}.");
        Ok(())
    }

    /// Resize the grid to the size typed, unless that cuts off a place.
    fn resize_to(&mut self, text: &str) -> Result<(), String> {
        let (cols, rows) = parse_size(text)?;
        let lost = self.doc.cut_off(cols, rows);
        if !lost.is_empty() {
            let more = match lost.len().saturating_sub(3) {
                0 => String::new(),
                n => format!(" and {n} more"),
            };
            let them = if lost.len() == 1 { "it" } else { "them" };
            return Err(format!(
                "Not resized: {cols}x{rows} would cut off {}{more}; move {them} inside first.",
                lost[..lost.len().min(3)].join(", ")
            ));
        }
        // Walls and terrain cut off go without a refusal, but not without a word.
        let (old_rows, old_cols) = self.doc.grid_size();
        let painted = (0..old_rows)
            .flat_map(|r| (0..old_cols).map(move |c| (r, c)))
            .filter(|&(r, c)| r >= rows || c >= cols)
            .filter(|&(r, c)| self.doc.cell(r, c).is_some_and(|x| x != FREE))
            .count();
        if self.doc.resize(cols, rows) {
            self.after_reshape();
            self.changed();
        }
        self.message = match painted {
            0 => format!("The grid is {cols}x{rows}."),
            n => format!(
                "The grid is {cols}x{rows}; {n} painted cell{} cut off (u undoes).",
                if n == 1 { " was" } else { "s were" }
            ),
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    pub(super) fn a_class_is_parsed_as_typed_and_judged_by_the_loader() {
        let t = parse_class(" ~  20   deep river ").expect("parses");
        assert_eq!(
            (t.char, t.name.as_str(), t.cost),
            ('~', "deep river", Some(20.0))
        );
        assert_eq!(parse_class("w 1e-3").expect("parses").name, "terrain w");
        assert!(parse_class("ww 3").is_err());
        assert!(parse_class("~ x").is_err());
        assert!(check_classes(std::slice::from_ref(&t)).is_ok());
        let twin = TerrainSpec {
            name: "other".into(),
            ..t.clone()
        };
        let why = check_classes(&[t, twin]).expect_err("a shared character");
        assert!(
            why.contains("terrain class `~` (other) uses the character '~', as terrain class `~` (deep river) does"),
            "{why}"
        );
        let many: Vec<TerrainSpec> = (b'a'..=b'z')
            .chain(b'0'..=b'9')
            .map(|c| TerrainSpec {
                char: char::from(c),
                name: format!("t{c}"),
                cost: Some(2.0),
            })
            .collect();
        let why = check_classes(&many).expect_err("36 classes");
        assert!(why.contains("the limit is 32"), "{why}");
    }

    /// The loader's words in the editor's: a class by its character and name (the "terrain
    /// class 0" of the file's list meant nothing on the editor's screen), a place as teach
    /// writes it (not the file's `Cell(1, 1)`); what is not a class or a place is left alone.
    #[test]
    pub(super) fn loader_sentences_name_classes_and_places_as_the_screens_do() {
        let mud = TerrainSpec {
            char: 'm',
            name: "mud".into(),
            cost: Some(4.0),
        };
        let river = TerrainSpec {
            char: '~',
            name: "river".into(),
            cost: None,
        };
        let list = [mud, river];
        assert_eq!(
            name_classes("terrain class 1 (\"river\") has no cost", &list),
            "terrain class `~` (river) has no cost"
        );
        assert_eq!(
            name_classes("terrain class 1 uses 'm', as terrain class 0 does", &list),
            "terrain class `~` (river) uses 'm', as terrain class `m` (mud) does"
        );
        assert_eq!(
            name_classes("terrain class 7 and terrain class", &list),
            "terrain class 7 and terrain class"
        );
        assert_eq!(
            place_words("train start Cell(0, 2) is also a test start"),
            "train start (0, 2) is also a test start"
        );
        assert_eq!(
            place_words("a star at Pose(x: 30, y: -4, heading: 1); Cellar (C(1, 2)) Pose(x)"),
            "a star at (x 30, y -4, h 1); Cellar (C(1, 2)) Pose(x)"
        );
        assert_eq!(place_words("Cell(1, 2"), "Cell(1, 2");
        assert_eq!(place_words("CP"), "CP");
    }

    #[test]
    pub(super) fn a_size_is_cols_by_rows_within_the_grid_limits() {
        assert_eq!(parse_size(" 17x3 "), Ok((17, 3)));
        assert_eq!(parse_size("2X256"), Ok((2, 256)));
        for bad in ["1x3", "3x257", "3", "x", "3x", "-3x4", "3 x 4 x 5"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }
}
