//! An object's category from its node name, read as a person reads a compound name: `FloorLamp`
//! is a lamp, `bedside_table` a table, `Wall_Shelf` a shelf, `Bedroom_Chair` a chair.

use super::Category;

/// Words naming a category; a word matches inside a token (`Bookshelf`, `Sofabed`), earlier
/// entries first (`armchair` before `chair`).
const WORDS: &[(&[&str], Category)] = &[
    (&["floor", "ground"], Category::Floor),
    (&["wall"], Category::Wall),
    (&["door"], Category::Door),
    (&["window"], Category::Window),
    (&["sofa", "couch"], Category::Sofa),
    (&["armchair"], Category::Armchair),
    (&["stool", "ottoman", "pouf", "toilet"], Category::Stool),
    (&["chair", "seat"], Category::Chair),
    (&["bed"], Category::Bed),
    (&["desk"], Category::Desk),
    (&["table"], Category::Table),
    (&["shelf", "shelves", "bookcase", "cabinet", "drawer", "wardrobe"], Category::Shelf),
    (&["lamp", "light"], Category::Lamp),
];

/// Tokens that contain a category's word but name a room, a place or a cover, not the object.
const NOT_THE_OBJECT: &[&str] = &["bedroom", "bedside", "tablecloth", "wallpaper", "seatbelt"];

impl Category {
    /// Category from a node name (`Couch_L.002` -> Sofa); `None` for names that say nothing. A lamp
    /// is named by where it stands (a floor, table, desk or wall lamp), so a lamp word wins; the room's
    /// own parts (floor, wall, door, window) name a piece of furniture only where no furniture word does
    /// (`Wall_Cabinet`); of two furniture words the last is the object, as in English compounds
    /// (`sofa_table`, `desk_chair`).
    pub fn from_name(name: &str) -> Option<Category> {
        let found: Vec<Category> = tokens(name).iter().filter_map(|t| of_token(t)).collect();
        let structure =
            |c: &Category| matches!(c, Category::Floor | Category::Wall | Category::Door | Category::Window);
        if found.contains(&Category::Lamp) {
            return Some(Category::Lamp);
        }
        found.iter().rev().find(|c| !structure(c)).or(found.last()).copied()
    }
}

fn of_token(token: &str) -> Option<Category> {
    if NOT_THE_OBJECT.contains(&token) {
        return None;
    }
    WORDS.iter().find(|(words, _)| words.iter().any(|w| token.contains(w))).map(|&(_, c)| c)
}

/// The lower-case words of a name: split at anything not a letter, and where a lower-case letter
/// meets an upper-case one (`FloorLamp`, `Table_RoundSmall2.001`).
pub fn tokens(name: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut prev_lower = false;
    for ch in name.chars() {
        let boundary = !ch.is_ascii_alphabetic() || (prev_lower && ch.is_ascii_uppercase());
        if boundary && !word.is_empty() {
            out.push(std::mem::take(&mut word));
        }
        if ch.is_ascii_alphabetic() {
            word.push(ch.to_ascii_lowercase());
        }
        prev_lower = ch.is_ascii_lowercase();
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(name: &str) -> Option<Category> {
        Category::from_name(name)
    }

    #[test]
    fn single_words_keep_their_category() {
        assert_eq!(of("Couch_L.002"), Some(Category::Sofa));
        assert_eq!(of("Bed_King"), Some(Category::Bed));
        assert_eq!(of("Table_RoundSmall2"), Some(Category::Table));
        assert_eq!(of("Bookshelf"), Some(Category::Shelf));
        assert_eq!(of("Armchair"), Some(Category::Armchair));
        assert_eq!(of("Kitchen_Cabinet1"), Some(Category::Shelf));
        assert_eq!(of("floor"), Some(Category::Floor));
        assert_eq!(of("wall_north"), Some(Category::Wall));
        assert_eq!(of("NightStand_1"), None);
        assert_eq!(of("Bathroom_Toilet2"), Some(Category::Stool));
        assert_eq!(of("node_7"), None);
    }

    #[test]
    fn a_lamp_is_named_by_where_it_stands() {
        for name in ["Light_Floor1", "FloorLamp", "floor_lamp", "Table_Lamp", "DeskLight", "WallLamp.003"] {
            assert_eq!(of(name), Some(Category::Lamp), "{name}");
        }
    }

    #[test]
    fn furniture_words_name_the_object_over_the_room() {
        assert_eq!(of("Wall_Shelf"), Some(Category::Shelf));
        assert_eq!(of("WallCabinet_02"), Some(Category::Shelf));
        assert_eq!(of("Bedroom_Chair"), Some(Category::Chair));
        assert_eq!(of("bedside_table"), Some(Category::Table));
        assert_eq!(of("sofa_table"), Some(Category::Table));
        assert_eq!(of("DeskChair"), Some(Category::Chair));
        assert_eq!(of("Door_Frame"), Some(Category::Door));
    }
}
