//! The frames table of `shgrain fit --frames`: one row per fitted grain with its principal
//! frame (centroid, rotation rows = local axes in world coordinates, principal inertias,
//! volume, semi-axes), the fit's star-shape fractions and ray count, and what triage did.
//! Numbers in Rust's shortest round-trip form; the name is quoted when it needs it and the two
//! text columns always (RFC 4180, [`crate::io::csv_text`]).

use crate::frame::Frame;

/// The header line (with its newline).
pub const HEADER: &str = "name,cx,cy,cz,r00,r01,r02,r10,r11,r12,r20,r21,r22,I1,I2,I3,volume,a,b,c,multi_crossing_fraction,miss_fraction,n_rays,shell_faces,set_aside,triage\n";

/// What a frames row says about the fit and the triage besides the frame.
#[derive(Debug, Clone, Copy)]
pub struct FitSummary<'a> {
    /// Fraction of rays that crossed the surface more than once.
    pub multi_fraction: f64,
    /// Fraction of rays that missed the surface.
    pub miss_fraction: f64,
    /// Rays cast.
    pub n_rays: usize,
    /// Triangles of the outer shell that was fitted.
    pub shell_faces: usize,
    /// The parts triage set aside (a summary).
    pub set_aside: &'a str,
    /// Triage's verdict and reason.
    pub triage: &'a str,
}

/// One row (with its newline).
pub fn row(name: &str, f: &Frame, s: &FitSummary) -> String {
    let r = &f.rotation;
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
        crate::io::csv_text::field(name),
        f.centroid[0],
        f.centroid[1],
        f.centroid[2],
        r[0][0],
        r[0][1],
        r[0][2],
        r[1][0],
        r[1][1],
        r[1][2],
        r[2][0],
        r[2][1],
        r[2][2],
        f.moments[0],
        f.moments[1],
        f.moments[2],
        f.volume,
        f.semi_axes[0],
        f.semi_axes[1],
        f.semi_axes[2],
        s.multi_fraction,
        s.miss_fraction,
        s.n_rays,
        s.shell_faces,
        crate::io::csv_text::quoted(s.set_aside),
        crate::io::csv_text::quoted(s.triage)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grain name with a comma and quotes, and notes with quotes, read back unchanged by an
    /// RFC 4180 reader (the `csv` crate), every number in its column.
    #[test]
    fn awkward_names_read_back() {
        let f = Frame {
            centroid: [1.0, 2.0, 3.0],
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            moments: [3.0, 2.0, 1.0],
            volume: 4.5,
            semi_axes: [1.0, 1.5, 2.0],
            third_moments: [0.0; 3],
        };
        let name = "grain \"7\", scan 2.stl";
        let s = FitSummary {
            multi_fraction: 0.25,
            miss_fraction: 0.0,
            n_rays: 1000,
            shell_faces: 12,
            set_aside: "1 part, \"sliver\"",
            triage: "usable: closed",
        };
        let text = format!("{HEADER}{}", row(name, &f, &s));
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        let rec = rdr.records().next().unwrap().unwrap();
        assert_eq!(rec.len(), HEADER.split(',').count());
        assert_eq!(&rec[0], name);
        assert_eq!(&rec[1], "1");
        assert_eq!(&rec[16], "4.5");
        assert_eq!(&rec[22], "1000");
        assert_eq!(&rec[24], "1 part, \"sliver\"");
        assert_eq!(&rec[25], "usable: closed");
        // a plain name is written as it is
        assert!(row("plain.stl", &f, &s).starts_with("plain.stl,1,2,3,"));
    }
}
