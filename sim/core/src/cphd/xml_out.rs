//! A small XML text writer: elements, leaves and attributes, indented two spaces, with
//! numbers in Rust's shortest round-trip form (so a reader gets the f64 back exactly).

/// XML text under construction.
pub struct XmlOut {
    out: String,
    open: Vec<&'static str>,
}

/// Escape text for element content and attribute values.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An f64 as XML Schema `xs:double` text: shortest round-trip digits, exponent when large
/// or small (`6000000000.0`, `1e-10`). Callers pass finite values.
pub fn num(v: f64) -> String {
    format!("{v:?}")
}

impl XmlOut {
    /// A document whose root element `root` has the default namespace `ns`.
    pub fn new(root: &'static str, ns: &str) -> Self {
        let mut x = Self {
            out: String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"),
            open: Vec::new(),
        };
        x.out
            .push_str(&format!("<{root} xmlns=\"{}\">\n", escape(ns)));
        x.open.push(root);
        x
    }

    fn indent(&mut self) {
        self.out.push_str(&"  ".repeat(self.open.len()));
    }

    /// Open element `tag` with attributes.
    pub fn open_with(&mut self, tag: &'static str, attrs: &[(&str, String)]) -> &mut Self {
        self.indent();
        self.out.push('<');
        self.out.push_str(tag);
        for (k, v) in attrs {
            self.out.push_str(&format!(" {k}=\"{}\"", escape(v)));
        }
        self.out.push_str(">\n");
        self.open.push(tag);
        self
    }

    /// Open element `tag`.
    pub fn open(&mut self, tag: &'static str) -> &mut Self {
        self.open_with(tag, &[])
    }

    /// Close the innermost open element.
    pub fn close(&mut self) -> &mut Self {
        if let Some(tag) = self.open.pop() {
            self.indent();
            self.out.push_str(&format!("</{tag}>\n"));
        }
        self
    }

    /// `<tag attrs>text</tag>`.
    pub fn leaf_with(&mut self, tag: &str, attrs: &[(&str, String)], text: &str) -> &mut Self {
        self.indent();
        self.out.push('<');
        self.out.push_str(tag);
        for (k, v) in attrs {
            self.out.push_str(&format!(" {k}=\"{}\"", escape(v)));
        }
        self.out.push_str(&format!(">{}</{tag}>\n", escape(text)));
        self
    }

    /// `<tag>text</tag>`.
    pub fn leaf(&mut self, tag: &str, text: &str) -> &mut Self {
        self.leaf_with(tag, &[], text)
    }

    /// `<tag>number</tag>`.
    pub fn leaf_num(&mut self, tag: &str, v: f64) -> &mut Self {
        self.leaf(tag, &num(v))
    }

    /// `<tag><X>..</X><Y>..</Y><Z>..</Z></tag>`.
    pub fn xyz(&mut self, tag: &'static str, v: [f64; 3]) -> &mut Self {
        self.open(tag);
        self.leaf_num("X", v[0])
            .leaf_num("Y", v[1])
            .leaf_num("Z", v[2]);
        self.close()
    }

    /// `<tag><tag1>a</tag1><tag2>b</tag2></tag>`.
    pub fn pair(&mut self, tag: &'static str, names: [&str; 2], v: [f64; 2]) -> &mut Self {
        self.open(tag);
        self.leaf_num(names[0], v[0]).leaf_num(names[1], v[1]);
        self.close()
    }

    /// The document, every element closed.
    pub fn finish(mut self) -> String {
        while !self.open.is_empty() {
            self.close();
        }
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_nested_escaped_elements_and_exact_numbers() {
        let mut x = XmlOut::new("CPHD", "urn:x");
        x.open("A")
            .leaf("B", "a<b & \"c\"")
            .leaf_with("P", &[("name", "k&v".into())], "1");
        x.xyz("Pos", [0.1, -2.5, 1e300]);
        let s = x.finish();
        assert_eq!(
            s,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<CPHD xmlns=\"urn:x\">\n  <A>\n    \
             <B>a&lt;b &amp; &quot;c&quot;</B>\n    <P name=\"k&amp;v\">1</P>\n    <Pos>\n      \
             <X>0.1</X>\n      <Y>-2.5</Y>\n      <Z>1e300</Z>\n    </Pos>\n  </A>\n</CPHD>\n"
        );
        for v in [6e9, 1.0 / 3.0, -1e-10, 299_792_458.0] {
            assert_eq!(num(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }
}
