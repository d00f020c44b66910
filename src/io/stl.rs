//! STL, binary and ASCII: decoding to a triangle soup, and binary output.
//!
//! The format is told from the bytes, not from the header text: a file whose size is exactly
//! `84 + 50·n` (`n` = the little-endian face count at byte 80) is binary, whatever its
//! 80-byte header says; many exporters (Materialise `COLOR=…MATERIAL=…`, SolidWorks
//! `solid …`) write headers that start like ASCII STL. Only a file whose size does not fit
//! and that starts with `solid` (after optional white space) is read as ASCII.
//!
//! Every function here works on bytes in memory; the errors say what is wrong and where
//! (byte size, line, vertex number), and the caller ([`crate::io::mesh`]) adds the file name.

use crate::error::{Error, Result};
use std::io::Write;

/// A triangle soup: three corners per triangle, as stored in STL.
pub type Soup = Vec<[[f32; 3]; 3]>;

/// Which STL flavour a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StlKind {
    /// Binary: 80-byte header, `u32` face count, 50 bytes per face.
    Binary,
    /// ASCII: `solid … facet normal … outer loop vertex … endloop endfacet … endsolid`.
    Ascii,
}

/// Decides whether `bytes` hold binary or ASCII STL (see the module docs for the rule).
///
/// # Errors
/// [`Error::Parse`] for an empty file, or a file shorter than a binary header that is not
/// ASCII STL either.
pub fn sniff_stl(bytes: &[u8]) -> Result<StlKind> {
    if bytes.is_empty() {
        return Err(Error::Parse("empty file (0 bytes)".into()));
    }
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if bytes.len() as u64 == 84 + 50 * n {
            return Ok(StlKind::Binary);
        }
    }
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(bytes.len());
    let head = &bytes[start..];
    if head.len() >= 5 && head[..5].eq_ignore_ascii_case(b"solid") && looks_like_text(bytes) {
        return Ok(StlKind::Ascii);
    }
    Ok(StlKind::Binary)
}

/// True when the first kilobyte holds no NUL or other control bytes except white space.
fn looks_like_text(bytes: &[u8]) -> bool {
    bytes.iter().take(1024).all(|&b| b == b'\n' || b == b'\r' || b == b'\t' || (0x20..0x7f).contains(&b))
}

/// Decodes an STL file of either kind (see [`sniff_stl`]) to a triangle soup.
///
/// # Errors
/// As [`sniff_stl`], [`read_stl_binary_soup`] and [`read_stl_ascii_soup`].
pub fn read_stl_soup(bytes: &[u8]) -> Result<Soup> {
    match sniff_stl(bytes)? {
        StlKind::Binary => read_stl_binary_soup(bytes),
        StlKind::Ascii => read_stl_ascii_soup(bytes),
    }
}

/// Decodes binary STL: checks that the size is `84 + 50·n` for the declared face count `n`,
/// then reads the corners (normals and attribute bytes are ignored: orientation comes from
/// the corner order) and checks that every coordinate is finite.
///
/// # Errors
/// [`Error::Parse`]: file shorter than 84 bytes; truncated (size below `84 + 50·n`, saying in
/// which triangle it ends); size above it (the face count disagrees with the size); a NaN or
/// infinite coordinate (naming the soup vertex `3·f + k`, triangle `f`, corner `k`).
///
/// # Performance
/// One pass over the bytes, O(#F); no allocation besides the output.
pub fn read_stl_binary_soup(bytes: &[u8]) -> Result<Soup> {
    if bytes.len() < 84 {
        return Err(Error::Parse(format!("truncated binary STL: {} bytes, less than the 84 of the header and face count", bytes.len())));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = 84 + 50 * n;
    let have = bytes.len() as u64;
    if have < expected {
        return Err(Error::Parse(format!(
            "truncated binary STL: the header declares {n} triangles ({expected} bytes) but the file has {have} bytes \
             (it ends inside triangle {})",
            (have - 84) / 50
        )));
    }
    if have > expected {
        let fit = (have - 84) as f64 / 50.0;
        return Err(Error::Parse(format!(
            "binary STL face count disagrees with the file size: the header declares {n} triangles ({expected} bytes) \
             but the file has {have} bytes (room for {fit} triangles)"
        )));
    }
    let body = &bytes[84..];
    let mut soup: Soup = Vec::with_capacity(n as usize);
    let mut all_finite = true;
    for rec in body.chunks_exact(50) {
        let c = &rec[12..48];
        let f = |i: usize| f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]]);
        let t = [[f(0), f(1), f(2)], [f(3), f(4), f(5)], [f(6), f(7), f(8)]];
        all_finite &= t.iter().flatten().all(|x| x.is_finite());
        soup.push(t);
    }
    if !all_finite {
        let (f, k) = first_non_finite(&soup).expect("some coordinate is not finite");
        return Err(Error::Parse(format!("vertex {} (triangle {f}, corner {k}) has a non-finite coordinate {:?}", 3 * f + k, soup[f][k])));
    }
    Ok(soup)
}

fn first_non_finite(soup: &Soup) -> Option<(usize, usize)> {
    for (f, t) in soup.iter().enumerate() {
        for (k, p) in t.iter().enumerate() {
            if !p.iter().all(|x| x.is_finite()) {
                return Some((f, k));
            }
        }
    }
    None
}

/// Decodes ASCII STL. Keywords are matched case-insensitively; several `solid` blocks are
/// concatenated; each `outer loop` must hold exactly three vertices.
///
/// # Errors
/// [`Error::Parse`] naming the line of the first unexpected token, unreadable number,
/// loop that is not a triangle, missing `endsolid`, or NaN/infinite coordinate (with the
/// vertex number); a file with no facet at all.
pub fn read_stl_ascii_soup(bytes: &[u8]) -> Result<Soup> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::Parse(format!("ASCII STL: line {line}: bytes that are not text"))
    })?;
    let mut toks = Tokens::new(text);
    let mut soup = Soup::new();
    let (l, t) = toks.next("`solid`")?;
    expect(l, t, "solid")?;
    // the optional name of a solid: the rest of its line
    let mut skip_line = l;
    loop {
        let (l, t) = toks.next("`facet` or `endsolid`")?;
        if l == skip_line {
            continue;
        }
        if t.eq_ignore_ascii_case("endsolid") {
            match toks.end_solid(l)? {
                None => break,
                Some(l2) => {
                    skip_line = l2;
                    continue;
                }
            }
        }
        if !t.eq_ignore_ascii_case("facet") {
            return Err(Error::Parse(format!("ASCII STL: line {l}: expected `facet` or `endsolid`, found `{}`", shorten(t))));
        }
        skip_line = 0;
        let tri = read_facet(&mut toks, soup.len())?;
        soup.push(tri);
    }
    if soup.is_empty() {
        return Err(Error::Parse("ASCII STL: no facets".into()));
    }
    Ok(soup)
}

/// The whitespace-separated tokens of an ASCII STL, each with its line number, and a cursor.
struct Tokens<'a> {
    toks: Vec<(usize, &'a str)>,
    at: usize,
    last_line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let toks = text.lines().enumerate().flat_map(|(i, l)| l.split_ascii_whitespace().map(move |t| (i + 1, t))).collect();
        Tokens { toks, at: 0, last_line: text.lines().count().max(1) }
    }

    /// The next token; an error saying that the file ends where `what` was expected.
    fn next(&mut self, what: &str) -> Result<(usize, &'a str)> {
        let r = self
            .toks
            .get(self.at)
            .copied()
            .ok_or_else(|| Error::Parse(format!("ASCII STL: line {}: file ends where {what} was expected", self.last_line)));
        self.at += 1;
        r
    }

    /// After `endsolid` on line `l`: skips the solid's name (the rest of that line); `None` at
    /// the end of the file, else the line of the next `solid` keyword.
    fn end_solid(&mut self, l: usize) -> Result<Option<usize>> {
        while matches!(self.toks.get(self.at), Some(&(l2, _)) if l2 == l) {
            self.at += 1;
        }
        match self.toks.get(self.at) {
            None => Ok(None),
            Some(&(l2, t2)) => {
                self.at += 1;
                expect(l2, t2, "solid")?;
                Ok(Some(l2))
            }
        }
    }
}

/// The token `t` on line `l` must be the keyword `want` (any case).
fn expect(l: usize, t: &str, want: &str) -> Result<()> {
    if t.eq_ignore_ascii_case(want) {
        Ok(())
    } else {
        Err(Error::Parse(format!("ASCII STL: line {l}: expected `{want}`, found `{}`", shorten(t))))
    }
}

/// The token `t` on line `l` as a number.
fn number(l: usize, t: &str) -> Result<f32> {
    t.parse::<f32>().map_err(|_| Error::Parse(format!("ASCII STL: line {l}: `{}` is not a number", shorten(t))))
}

/// Facet `f` after its `facet` keyword: the normal (read, not used), the loop of exactly
/// three vertices, `endfacet`.
#[allow(clippy::needless_range_loop)] // k also numbers the vertex in messages
fn read_facet(toks: &mut Tokens, f: usize) -> Result<[[f32; 3]; 3]> {
    let (l, t) = toks.next("`normal`")?;
    expect(l, t, "normal")?;
    for _ in 0..3 {
        let (l, t) = toks.next("a normal component")?;
        number(l, t)?;
    }
    let (l, t) = toks.next("`outer`")?;
    expect(l, t, "outer")?;
    let (l, t) = toks.next("`loop`")?;
    expect(l, t, "loop")?;
    let mut tri = [[0f32; 3]; 3];
    for k in 0..4 {
        let (l, t) = toks.next("`vertex` or `endloop`")?;
        if k == 3 {
            if t.eq_ignore_ascii_case("vertex") {
                return Err(Error::Parse(format!(
                    "ASCII STL: line {l}: facet {f} has more than three vertices (only triangles are allowed)"
                )));
            }
            expect(l, t, "endloop")?;
            break;
        }
        if t.eq_ignore_ascii_case("endloop") {
            return Err(Error::Parse(format!("ASCII STL: line {l}: facet {f} has only {k} vertices")));
        }
        expect(l, t, "vertex")?;
        for c in 0..3 {
            let (l, t) = toks.next("a vertex coordinate")?;
            tri[k][c] = coordinate(l, t, f, k)?;
        }
    }
    let (l, t) = toks.next("`endfacet`")?;
    expect(l, t, "endfacet")?;
    Ok(tri)
}

/// The token `t` on line `l` as a finite coordinate of corner `k` of facet `f`.
fn coordinate(l: usize, t: &str, f: usize, k: usize) -> Result<f32> {
    let x = number(l, t)?;
    if !x.is_finite() {
        // a finite decimal beyond ±3.4e38 rounds to an f32 infinity: say so
        let why = match t.parse::<f64>() {
            Ok(d) if d.is_finite() => format!("`{}` is beyond the range of STL's 32-bit floats (±3.4e38): rescale the mesh", shorten(t)),
            _ => format!("a non-finite coordinate `{}`", shorten(t)),
        };
        return Err(Error::Parse(format!("ASCII STL: line {l}: vertex {} (facet {f}, corner {k}) has {why}", 3 * f + k)));
    }
    Ok(x)
}

fn shorten(t: &str) -> String {
    if t.chars().count() > 40 {
        format!("{}…", t.chars().take(40).collect::<String>())
    } else {
        t.to_string()
    }
}

/// Writes binary STL: an 80-byte header (`shgrain binary STL`, space-padded: it never
/// starts with `solid`), the face count, and per triangle the unit normal (computed from the
/// corners, zero for a degenerate triangle), the corners as `f32` and a zero attribute.
/// Positions are rounded to `f32`, as the format requires.
///
/// # Errors
/// [`Error::Io`] from the writer; [`Error::Param`] for more than `u32::MAX` triangles.
pub fn write_stl_binary(w: &mut dyn Write, mesh: &crate::Mesh) -> Result<()> {
    let n = u32::try_from(mesh.triangles.len())
        .map_err(|_| Error::Param(format!("{} triangles do not fit a binary STL", mesh.triangles.len())))?;
    let mut header = [b' '; 80];
    header[..18].copy_from_slice(b"shgrain binary STL");
    let mut buf = Vec::with_capacity(84 + 50 * n as usize);
    buf.extend_from_slice(&header);
    buf.extend_from_slice(&n.to_le_bytes());
    for f in 0..mesh.triangles.len() {
        let c = mesh.corners(f);
        let q = |p: [f64; 3]| [p[0] as f32 as f64, p[1] as f32 as f64, p[2] as f32 as f64];
        let (a, b, d) = (q(c[0]), q(c[1]), q(c[2]));
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        let nrm = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let len = (nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]).sqrt();
        let s = if len > 0.0 { 1.0 / len } else { 0.0 };
        for x in nrm {
            buf.extend_from_slice(&((x * s) as f32).to_le_bytes());
        }
        for p in c {
            for x in p {
                buf.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        buf.extend_from_slice(&[0, 0]);
    }
    w.write_all(&buf).map_err(|e| Error::Io(format!("writing STL: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut h = [0u8; 80];
        h[..header.len()].copy_from_slice(header);
        let mut b = h.to_vec();
        b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend_from_slice(&[0u8; 12]);
            for p in t {
                for x in p {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0, 0]);
        }
        b
    }

    const T: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    #[test]
    fn binary_with_solid_header_is_binary() {
        for h in [&b"solid a binary file in disguise"[..], b"COLOR=\x7f\x7f\x7f MATERIAL=", b"  solid x"] {
            let b = binary(h, &[T, T]);
            assert_eq!(sniff_stl(&b).unwrap(), StlKind::Binary);
            assert_eq!(read_stl_soup(&b).unwrap(), vec![T, T]);
        }
    }

    #[test]
    fn ascii_parses_and_errors_name_lines() {
        let good = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid x\n";
        assert_eq!(read_stl_soup(good.as_bytes()).unwrap(), vec![T]);
        let bad = good.replace("vertex 1 0 0", "vertex 1 zz 0");
        let e = read_stl_soup(bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("`zz` is not a number"), "{e}");
        let bad = good.replace("endloop", "endlop");
        let e = read_stl_soup(bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("expected `endloop`"), "{e}");
        let bad = good.replace("vertex 0 1 0", "vertex 0 nan 0");
        let e = read_stl_soup(bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("vertex 2") && e.contains("non-finite"), "{e}");
        let e = read_stl_soup(b"solid x\n facet normal 0 0 1\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("file ends"), "{e}");
    }

    #[test]
    fn truncated_and_mismatched_binary() {
        let b = binary(b"x", &[T, T, T]);
        let e = read_stl_soup(&b[..b.len() - 7]).unwrap_err().to_string();
        assert!(e.contains("truncated binary STL") && e.contains("ends inside triangle 2"), "{e}");
        let mut c = b.clone();
        c.extend_from_slice(&[0u8; 50]);
        let e = read_stl_soup(&c).unwrap_err().to_string();
        assert!(e.contains("face count disagrees") && e.contains("declares 3 triangles"), "{e}");
        let e = read_stl_soup(&b[..40]).unwrap_err().to_string();
        assert!(e.contains("truncated binary STL: 40 bytes"), "{e}");
        assert!(read_stl_soup(b"").unwrap_err().to_string().contains("empty file"));
    }

    #[test]
    fn binary_nan_names_the_vertex() {
        let mut t = [T, T];
        t[1][2][1] = f32::INFINITY;
        let e = read_stl_soup(&binary(b"", &t)).unwrap_err().to_string();
        assert!(e.contains("vertex 5 (triangle 1, corner 2)"), "{e}");
    }

    #[test]
    fn ascii_with_several_solids_and_names() {
        let one =
            "solid a b c\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a b c\n";
        let two = format!("{one}{}", one.replace("vertex 1 0 0", "vertex 2 0 0"));
        let s = read_stl_soup(two.as_bytes()).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1][1], [2.0, 0.0, 0.0]);
        let e = read_stl_soup(format!("{one}garbage").as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 10") && e.contains("expected `solid`"), "{e}");
        let e = read_stl_soup(one.replace("endloop", "vertex 1 1 1\nendloop").as_bytes()).unwrap_err().to_string();
        assert!(e.contains("more than three vertices"), "{e}");
    }
}
