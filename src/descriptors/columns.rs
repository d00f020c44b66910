//! The descriptor table every host shows: column names, units and order of a descriptor row
//! (`shgrain describe`'s CSV after `name,repr`, the C ABI's `shg_descriptor_name(i)`, the
//! C++ header, the Blender add-on and the MeshLab filter's output values all read it from
//! here), and the values of one [`Descriptors`] in that order.

use super::Descriptors;
use crate::frame::Frame;

/// One column of a descriptor row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// The column name (`shgrain describe`'s CSV header).
    pub name: &'static str,
    /// Its unit in terms of the input's length unit: `"1"` (dimensionless), `"length"`,
    /// `"length^2"`, `"length^3"`, `"length^5"` (inertia, density 1), `"1/length"`,
    /// `"1/length^2"`.
    pub unit: &'static str,
}

const fn col(name: &'static str, unit: &'static str) -> Column {
    Column { name, unit }
}

/// How many columns a descriptor row has.
pub const COLUMN_COUNT: usize = 25;

/// The columns of a descriptor row, in order: the columns, then extra ones.
pub const COLUMNS: [Column; COLUMN_COUNT] = [
    col("volume", "length^3"),
    col("area", "length^2"),
    col("cx", "length"),
    col("cy", "length"),
    col("cz", "length"),
    col("I1", "length^5"),
    col("I2", "length^5"),
    col("I3", "length^5"),
    col("a", "length"),
    col("b", "length"),
    col("c", "length"),
    col("EI", "1"),
    col("FI", "1"),
    col("sphericity", "1"),
    col("convexity", "1"),
    col("inscribed_radius", "length"),
    col("roundness", "1"),
    col("mean_H", "1/length"),
    col("mean_K", "1/length^2"),
    col("gauss_bonnet", "1"),
    col("hull_volume", "length^3"),
    col("inscribed_cx", "length"),
    col("inscribed_cy", "length"),
    col("inscribed_cz", "length"),
    col("corner_fraction", "1"),
];

impl Descriptors {
    /// The values of the row, in [`COLUMNS`] order.
    pub fn values(&self) -> [f64; COLUMN_COUNT] {
        let (c, m, s, i) = (self.centroid, self.moments, self.semi_axes, self.inscribed_center);
        [
            self.volume,
            self.area,
            c[0],
            c[1],
            c[2],
            m[0],
            m[1],
            m[2],
            s[0],
            s[1],
            s[2],
            self.ei,
            self.fi,
            self.sphericity,
            self.convexity,
            self.inscribed_radius,
            self.roundness,
            self.mean_h,
            self.mean_k,
            self.gauss_bonnet,
            self.hull_volume,
            i[0],
            i[1],
            i[2],
            self.corner_fraction,
        ]
    }

    /// Descriptors of an SH form fitted in `frame`, reported as `shgrain describe` reports a
    /// mesh's SH row: the two points (centroid, inscribed-sphere centre) moved to world
    /// coordinates by [`Frame::to_world`]; the other values are the same in both frames.
    pub fn to_world(&mut self, frame: &Frame) {
        self.centroid = frame.to_world(self.centroid);
        self.inscribed_center = frame.to_world(self.inscribed_center);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_units_known() {
        let mut names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), COLUMN_COUNT);
        let units = ["1", "length", "length^2", "length^3", "length^5", "1/length", "1/length^2"];
        assert!(COLUMNS.iter().all(|c| units.contains(&c.unit)), "{COLUMNS:?}");
    }
}
