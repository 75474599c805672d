//! Terrain on both screens: a fixed palette of quiet backgrounds, one per terrain class (mud
//! brown, water blue, ...), in RGB with a 256-colour fallback, so the person sees what each cell
//! costs, and costs written as a person reads them ([`cost_text`]).

use crate::world::grid::Terrain;
use ratatui::style::Color;

/// A class's colours: RGB and the nearest quiet xterm 256-colour index.
type Swatch = ((u8, u8, u8), u8);

/// Mud: a dark brown.
const MUD: Swatch = ((94, 66, 40), 94);
/// Water (a river, a lake): a dark blue.
const WATER: Swatch = ((28, 52, 100), 17);
/// A bridge (wood): a greyish tan.
const WOOD: Swatch = ((112, 98, 72), 101);
/// The colours of further classes, in the order the map lists them.
const FURTHER: [Swatch; 5] = [
    ((48, 80, 44), 22),
    ((84, 58, 96), 53),
    ((92, 92, 92), 240),
    ((100, 92, 40), 58),
    ((40, 84, 84), 23),
];

/// The background of terrain class `t`, the `k`-th the map lists: by its name where it names
/// mud, water or a bridge, else from a fixed list by `k` (the same colour in every session).
pub fn terrain_color(t: &Terrain, k: usize, truecolor: bool) -> Color {
    let name = t.name.to_lowercase();
    let has = |words: &[&str]| words.iter().any(|w| name.contains(w));
    let ((r, g, b), i) = if has(&["mud", "swamp", "bog"]) {
        MUD
    } else if has(&["water", "river", "lake", "sea", "pond"]) {
        WATER
    } else if has(&["bridge", "wood", "plank"]) {
        WOOD
    } else {
        FURTHER[k % FURTHER.len()]
    };
    if truecolor {
        Color::Rgb(r, g, b)
    } else {
        Color::Indexed(i)
    }
}

/// A cost to one decimal, without a trailing `.0` (`41`, `40.8`).
pub fn cost_text(c: f64) -> String {
    // -0 (an empty path's cost) is 0.
    let t = format!("{:.1}", c + 0.0);
    t.strip_suffix(".0")
        .map_or_else(|| t.clone(), str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(name: &str) -> Terrain {
        Terrain {
            ch: 'x',
            name: name.into(),
            cost: 2.0,
        }
    }

    #[test]
    fn named_classes_get_their_colour_and_others_differ_by_position() {
        let mud = terrain_color(&class("mud"), 3, true);
        let river = terrain_color(&class("River"), 0, true);
        assert_ne!(mud, river);
        assert_eq!(mud, terrain_color(&class("deep mud"), 0, true));
        assert_ne!(
            terrain_color(&class("sand"), 0, true),
            terrain_color(&class("scree"), 1, true)
        );
        assert!(matches!(
            terrain_color(&class("sand"), 7, false),
            Color::Indexed(_)
        ));
    }
}
