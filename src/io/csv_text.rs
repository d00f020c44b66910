//! Text fields of the CSV files shgrain writes (grain names, triage notes), quoted as RFC 4180
//! says so that any CSV reader (the `csv` crate here, pandas, a spreadsheet) reads the text
//! back unchanged: a field holding a comma, a double quote or a line break is enclosed in
//! double quotes, with each `"` inside written `""`. Every CSV writer that writes a name goes
//! through [`field`].

use std::borrow::Cow;

/// `s` as one CSV field: unchanged when it holds no `,`, `"`, CR or LF, else quoted
/// (RFC 4180 §2.6–2.7).
pub fn field(s: &str) -> Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        Cow::Owned(quoted(s))
    } else {
        Cow::Borrowed(s)
    }
}

/// `s` as one CSV field that is always quoted (columns of free text), `"` written `""`.
pub fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every awkward name survives a write and a read by the `csv` crate (an RFC 4180 reader),
    /// and a plain name is written as it is.
    #[test]
    fn names_read_back_unchanged() {
        let names = ["plain-name.stl", "a,b.stl", "say \"hi\".stl", "two\nlines.stl", "cr\r.stl", "\"", ",", ""];
        let mut text = String::from("name,x\n");
        for n in names {
            text.push_str(&format!("{},1\n", field(n)));
        }
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        let back: Vec<String> = rdr.records().map(|r| r.unwrap()[0].to_string()).collect();
        assert_eq!(back, names);
        assert_eq!(field("plain-name.stl"), "plain-name.stl");
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(quoted("no comma"), "\"no comma\"");
    }
}
