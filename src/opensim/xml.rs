//! A small writer of OpenSim XML documents over `xmlwriter`.

use xmlwriter::{Indent, Options, XmlWriter};

/// The XML format version written (OpenSim 4.0; every 4.x reads it).
const VERSION: &str = "40000";

/// An `OpenSimDocument` being written.
pub(crate) struct Document(XmlWriter);

impl Document {
    /// A document whose root object is `<kind name="name">`.
    pub fn new(kind: &str, name: &str) -> Document {
        let mut w = XmlWriter::new(Options {
            indent: Indent::Spaces(2),
            ..Options::default()
        });
        w.write_declaration();
        w.start_element("OpenSimDocument");
        w.write_attribute("Version", VERSION);
        let mut d = Document(w);
        d.open(kind, Some(name));
        d
    }

    /// Start the element `tag`, named `name` when given.
    pub fn open(&mut self, tag: &str, name: Option<&str>) {
        self.0.start_element(tag);
        if let Some(n) = name {
            self.0.write_attribute("name", n);
        }
    }

    /// End the innermost open element.
    pub fn close(&mut self) {
        self.0.end_element();
    }

    /// `<tag>text</tag>` on one line (xmlwriter escapes `<`; `&` is escaped here).
    pub fn leaf(&mut self, tag: &str, text: &str) {
        self.0.start_element(tag);
        self.0.set_preserve_whitespaces(true);
        self.0.write_text(&text.replace('&', "&amp;"));
        self.0.end_element();
        self.0.set_preserve_whitespaces(false);
    }

    /// The document's text, every element closed.
    pub fn finish(self) -> String {
        self.0.end_document() + "\n"
    }
}

/// Three numbers as OpenSim writes a `Vec3`: space-separated, each in its shortest exact form.
pub(crate) fn vec3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: the root object, a leaf with escaped text, and the version.
    #[test]
    fn documents_nest_and_escape() {
        let mut d = Document::new("Model", "m");
        d.leaf("credits", "a < b & c");
        d.leaf("gravity", &vec3([0.0, -9.81, 0.0]));
        let text = d.finish();
        assert!(text.starts_with("<?xml version=\"1.0\""), "{text}");
        assert!(text.contains("<OpenSimDocument Version=\"40000\">"), "{text}");
        assert!(text.contains("<Model name=\"m\">"), "{text}");
        assert!(text.contains("<credits>a &lt; b &amp; c</credits>"), "{text}");
        assert!(text.contains("<gravity>0 -9.81 0</gravity>"), "{text}");
        assert!(text.trim_end().ends_with("</OpenSimDocument>"), "{text}");
    }
}
