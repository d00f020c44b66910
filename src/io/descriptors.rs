//! The descriptor CSV of `shgrain describe`: `name,repr,` then the columns of
//! [`crate::descriptors::COLUMNS`], one row per grain and representation; numbers with 17
//! significant digits (`{:.16e}`, round-trip exact).

use crate::descriptors::{Descriptors, COLUMNS};
use crate::io::csv_text::field as csv_field;

/// The header line (without its newline).
pub fn header() -> String {
    let mut h = String::from("name,repr");
    for c in &COLUMNS {
        h.push(',');
        h.push_str(c.name);
    }
    h
}

/// One row (without its newline); `name` is quoted when it holds a comma, a quote or a line
/// break.
pub fn csv_row(name: &str, d: &Descriptors) -> String {
    let mut row = format!("{},{}", csv_field(name), d.repr.as_str());
    for x in d.values() {
        row.push_str(&format!(",{x:.16e}"));
    }
    row
}

#[cfg(test)]
mod tests {
    /// The header `shgrain describe` has always written (files read by users' scripts).
    #[test]
    fn header_is_the_published_one() {
        assert_eq!(
            super::header(),
            "name,repr,volume,area,cx,cy,cz,I1,I2,I3,a,b,c,EI,FI,sphericity,convexity,inscribed_radius,roundness,mean_H,mean_K,gauss_bonnet,hull_volume,inscribed_cx,inscribed_cy,inscribed_cz,corner_fraction"
        );
    }
}
